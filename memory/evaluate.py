"""Evaluating a checkpoint on every split, and the user-mode ablation.

    python -m memory.evaluate [--checkpoint PATH] [--data data]
                              [--splits test,phrasing,combination,crowded20,crowded40,crowded60,handwritten]
                              [--out memory/results] [--limit N]

Command mode: EM, token F1, perplexity and well-formedness per split, with
and without constrained decoding, and EM per family.  User-behaviour mode
(test pairs whose plan has two or more parts): E_com given / zero vector /
E_hall, each with the user's first part as prefix (scored on the
continuation) and without (scored on the whole plan).  Writes eval.json,
and, from the checkpoint's history, the training curves as curves.png.

`handwritten` is not generated: it is the outside set in `memory/testsets/`,
written by hand from the contract alone and never used for training or
model selection.  `api_exact_match` scores any set through the contract's
own interface (`EpisodicMemory.from_commands`), as an outsider would.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from core.cli_types import OneLineParser, int_in
from core.language import sequence_text
from core.paths import writable_folder
from memory import checkpoint
from memory.dataset import CROWDED_SIZES
from memory.episodic import EpisodicMemory
from memory.errors import MemoryInputError
from memory.model import EpisodicNet
from memory.scoring import Example, evaluate, is_determined, user_examples
from memory.splitfiles import dataset_folder
from memory.train import load_examples
from memory.vocab import Vocab

RESULTS = Path(__file__).resolve().parent / "results"
#: Sets that are not generated: the split name, then its file.
OUTSIDE = {"handwritten": Path(__file__).resolve().parent / "testsets" / "handwritten.tsv"}
SPLITS = ("test", "phrasing", "combination", *(f"crowded{n}" for n in CROWDED_SIZES), *OUTSIDE)
#: Where an evaluation writes unless told: never over the tracked results.
DEFAULT_OUT = Path("runs") / "memory-eval"


def ablation(net: EpisodicNet, vocab: Vocab, examples: Sequence[Example]) -> list[dict[str, Any]]:
    """Rows of the paper's ablation on every pair of two or more parts
    ("pairs": "all"), and, with the prefix, on the pairs whose objects and
    prefix settle the continuation ("determined")."""
    users = user_examples(examples)
    settled = [u for u in users if is_determined(u)]
    rows = []
    for mode, label in (("command", "E_com given"), ("zero", "zero vector"), ("hall", "E_hall")):
        for with_prefix in (True, False):
            cases = users if with_prefix else [replace(u, plan=u.prefix + u.plan, prefix=()) for u in users]
            rows.append({"encoder": label, "prefix": with_prefix, "pairs": "all",
                         **evaluate(net, vocab, cases, mode=mode, by_family=True)})
        rows.append({"encoder": label, "prefix": True, "pairs": "determined",
                     **evaluate(net, vocab, settled, mode=mode, by_family=True)})
    return rows


def check_splits(splits: Sequence[str], source: str = "--splits") -> list[str]:
    """Known split names, each once, in the order given."""
    if isinstance(splits, str) or not splits:
        raise MemoryInputError(source, "", f"expected split names among {', '.join(SPLITS)}, got none")
    bad = next((s for s in splits if s not in SPLITS), None)
    if bad is not None:
        raise MemoryInputError(source, "", f"expected split names among {', '.join(SPLITS)}, got {bad!r}")
    return list(dict.fromkeys(splits))


def run(path: Path, data: Path, splits: Sequence[str], limit: int | None = None) -> dict[str, Any]:
    splits = check_splits(splits, "splits")
    dataset_folder(data, "--data", [s for s in splits if s not in OUTSIDE])  # before the checkpoint loads
    files = {s: OUTSIDE.get(s, data / f"{s}.tsv") for s in splits}
    net, vocab, payload = checkpoint.load(path)
    out: dict[str, Any] = {"checkpoint": str(path), "splits": {}}
    for split in splits:
        ex = load_examples(files[split], limit)
        out["splits"][split] = {"constrained": evaluate(net, vocab, ex, by_family=True),
                                "unconstrained": evaluate(net, vocab, ex, constrained=False)}
    if "test" in splits:
        out["user_mode"] = ablation(net, vocab, load_examples(data / "test.tsv", limit))
    out["history"] = payload.get("metrics", {}).get("history", [])
    return out


def api_exact_match(memory: EpisodicMemory, rows: Sequence[tuple[str, list[str], str, str]],
                    batch: int = 256) -> dict[str, Any]:
    """EM of `memory.from_commands` on (command, objects, plan words, family)
    rows, overall and per family, and the share of well-typed plans."""
    from memory.grammar import well_typed

    plans: list[list[Any]] = []
    for i in range(0, len(rows), batch):
        plans += memory.from_commands([(c, o) for c, o, _, _ in rows[i:i + batch]])
    hits: dict[str, list[bool]] = {}
    for (_, _, want, family), plan in zip(rows, plans, strict=True):
        hits.setdefault(family, []).append(sequence_text(plan) == want)
    every = [h for hs in hits.values() for h in hs]
    return {"n": len(rows), "em": sum(every) / max(1, len(every)),
            "well_typed": sum(map(well_typed, plans)) / max(1, len(plans)),
            **{f"em[{f}]": sum(h) / len(h) for f, h in sorted(hits.items())}}


def table(result: dict[str, Any]) -> str:
    lines = ["| split | n | EM | F1 | ppl | well-formed | EM unconstrained | well-formed unconstrained |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for split, r in result["splits"].items():
        c, u = r["constrained"], r["unconstrained"]
        lines.append(f"| {split} | {c['n']} | {c['em']:.4f} | {c['f1']:.4f} | {c['ppl']:.3f} | {c['well_formed']:.4f} "
                     f"| {u['em']:.4f} | {u['well_formed']:.4f} |")
    if "user_mode" in result:
        lines += ["", "| user mode | prefix | pairs | n | EM | F1 | ppl | EM per family |",
                  "|---|---|---|---:|---:|---:|---:|---|"]
        for r in result["user_mode"]:
            per = ", ".join(f"{k[3:-1]} {v:.3f}" for k, v in r.items() if k.startswith("em["))
            lines.append(f"| {r['encoder']} | {'yes' if r['prefix'] else 'no'} | {r.get('pairs', 'all')} | {r['n']} "
                         f"| {r['em']:.4f} | {r['f1']:.4f} | {r['ppl']:.3f} | {per} |")
    fams = {k: v for split in result["splits"].values() for k, v in split["constrained"].items() if k.startswith("em[")}
    if fams:
        lines += ["", "EM per family (" + ", ".join(result["splits"]) + "): " + ", ".join(
            f"{k[3:-1]} " + "/".join(f"{s['constrained'].get(k, float('nan')):.3f}" for s in result["splits"].values())
            for k in fams)]
    return "\n".join(lines)


def plot(history: list[dict[str, Any]], path: Path) -> bool:
    """Training curves as the paper's Fig. 7: perplexity, EM and F1 per epoch, and E_hall's losses."""
    def rows(phase: str, *keys: str) -> list[dict[str, Any]]:  # a checkpoint's history is the file's: skip odd rows
        return [h for h in history if h.get("phase") == phase
                and all(isinstance(h.get(k), int | float) and not isinstance(h.get(k), bool) for k in keys)]

    main = rows("main", "epoch", "train_ppl", "val_ppl", "val_em", "val_f1")
    hall = rows("hall", "hall_loss")
    if not main:
        return False
    from matplotlib.figure import Figure  # the object API: no pyplot, the host's backend is untouched

    fig = Figure(figsize=(16, 3.5))
    ax = fig.subplots(1, 4)
    ep = [h["epoch"] for h in main]
    ax[0].plot(ep, [h["train_ppl"] for h in main], label="train")
    ax[0].plot(ep, [h["val_ppl"] for h in main], label="validation")
    ax[0].set_title("perplexity")
    ax[0].legend()
    ax[1].plot(ep, [h["val_em"] for h in main])
    ax[1].set_title("exact match (validation)")
    ax[2].plot(ep, [h["val_f1"] for h in main])
    ax[2].set_title("token F1 (validation)")
    # E_hall's phases one after the other: Eq. (4)'s distance, then the user phase's cross-entropy
    user = rows("user", "train_loss_hall")
    ax[3].plot(range(1, len(hall) + 1), [h["hall_loss"] for h in hall], "o-")
    ax[3].set_ylabel("Eq. (4) distance")
    right = ax[3].twinx()
    right.plot(range(len(hall) + 1, len(hall) + len(user) + 1), [h["train_loss_hall"] for h in user], "s-",
               color="C1")
    right.set_ylabel("user phase cross-entropy", color="C1")
    ax[3].set_title("E_hall (train): Eq. (4), then the user phase")
    for a in ax:
        a.set_xlabel("epoch")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    return True


def main(argv: Sequence[str] | None = None) -> int:
    ap = OneLineParser(prog="bt-exec memory eval", description="Evaluate an episodic memory checkpoint.")
    ap.add_argument("--checkpoint", type=Path, default=checkpoint.DEFAULT_CHECKPOINT)
    ap.add_argument("--data", type=Path, default=Path("data"))
    ap.add_argument("--splits", default=",".join(SPLITS))
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT,
                    help=f"folder for eval.json and curves.png (default {DEFAULT_OUT}; {RESULTS} only when named)")
    ap.add_argument("--limit", type=int_in(1), default=None)
    args = ap.parse_args(argv)
    splits = check_splits([s.strip() for s in args.splits.split(",")])
    writable_folder(args.out, "--out")
    result = run(args.checkpoint, args.data, splits, args.limit)
    print(table(result))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "eval.json").write_text(json.dumps(result, indent=2))
    if plot(result["history"], args.out / "curves.png"):
        print(f"wrote {args.out / 'curves.png'}")
    print(f"wrote {args.out / 'eval.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Episodic memory speed and accuracy, side by side.

    python bench/memory.py [--checkpoint NAME=PATH ...] [--n 1000] [--out bench/results/memory.json]

For every checkpoint (the shipped one by default; pass several to compare
cells or embeddings) and every decoder (greedy or beam 4, constrained or
not): batch-1 latency on one thread (on the test pairs, and on lists of
exactly 9 and 60 objects, the issue's two sizes), batched `from_commands`
throughput on two threads, exact match and F1 on the same iid and
held-out-phrasing pairs, all in this one process.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import torch  # noqa: E402

from memory.checkpoint import DEFAULT_CHECKPOINT  # noqa: E402
from memory.dataset import generate, write_splits  # noqa: E402
from memory.episodic import EpisodicMemory  # noqa: E402
from memory.scoring import evaluate  # noqa: E402
from memory.train import load_examples  # noqa: E402

DECODERS = (("greedy", 1, True), ("greedy, unconstrained", 1, False), ("beam 4", 4, True))


def sized(size: int, n: int = 200) -> list[tuple[str, list[str]]]:
    """`n` generated commands whose lists hold exactly `size` objects."""
    pairs = [(p.command, list(p.objects)) for p in generate(3 * n, 11, size=size)]
    return [p for p in pairs if len(p[1]) == size][:n]


def p50_ms(mem: EpisodicMemory, pairs: list[tuple[str, list[str]]]) -> tuple[float, float]:
    """Batch-1 latency, p50 and p95 in ms, after a warm-up."""
    for c, o in pairs[:20]:
        mem.from_command(c, o)
    lat = []
    for c, o in pairs:
        t = time.perf_counter()
        mem.from_command(c, o)
        lat.append(time.perf_counter() - t)
    lat.sort()
    return statistics.median(lat) * 1000, lat[int(0.95 * len(lat))] * 1000


def bench(name: str, mem: EpisodicMemory, data: Path, n: int) -> list[dict[str, Any]]:
    test = load_examples(data / "test.tsv", n)
    phrasing = load_examples(data / "phrasing.tsv", n)
    pairs = [(e.command, list(e.objects)) for e in test]
    nine, sixty = sized(9), sized(60)
    cfg = mem.net.cfg
    rows = []
    for decoder, beam, constrained in DECODERS:
        mem.beam, mem.constrained = beam, constrained
        torch.set_num_threads(1)
        p50, p95 = p50_ms(mem, pairs[:300])
        p50_9, _ = p50_ms(mem, nine)
        p50_60, _ = p50_ms(mem, sixty)
        torch.set_num_threads(2)
        t = time.perf_counter()
        mem.from_commands(pairs)
        rate = len(pairs) / (time.perf_counter() - t)
        iid = evaluate(mem.net, mem.vocab, test, constrained=constrained, beam=beam)
        phr = evaluate(mem.net, mem.vocab, phrasing, constrained=constrained, beam=beam)
        rows.append({"model": name, "cell": cfg.cell, "decoder": decoder, "p50_ms": p50, "p95_ms": p95,
                     "p50_ms_9_objects": p50_9, "p50_ms_60_objects": p50_60, "commands_per_s": rate, "em_iid": iid["em"],
                     "f1_iid": iid["f1"], "em_phrasing": phr["em"], "f1_phrasing": phr["f1"],
                     "well_formed": min(iid["well_formed"], phr["well_formed"])})
    mem.beam, mem.constrained = 1, True
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", action="append", default=None,
                    help="NAME=PATH (repeat to compare); default: the shipped checkpoint")
    ap.add_argument("--data", type=Path, default=ROOT / "data")
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "memory.json")
    args = ap.parse_args()
    if not (args.data / "test.tsv").exists():
        write_splits(args.data)
    models = [c.split("=", 1) for c in (args.checkpoint or [f"shipped={DEFAULT_CHECKPOINT}"])]
    rows: list[dict[str, Any]] = []
    meta: dict[str, Any] = {"machine": platform.machine(), "python": platform.python_version(),
                            "torch": torch.__version__, "n": args.n, "models": {}}
    for name, path in models:
        mem = EpisodicMemory.load(path)
        train = mem.payload.get("metrics", {})
        meta["models"][name] = {"path": path, "config": mem.net.cfg.to_dict(), "train_s": train.get("train_s"),
                                "embeddings": train.get("embeddings", "trained")}
        rows += bench(name, mem, args.data, args.n)
    print("| model | cell | decoder | p50 ms (1 thread) | p95 ms | p50 ms, 9 objects | p50 ms, 60 objects "
          "| commands/s (2 threads) | EM iid | F1 iid | EM phrasing | F1 phrasing | well-formed |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['model']} | {r['cell']} | {r['decoder']} | {r['p50_ms']:.1f} | {r['p95_ms']:.1f} "
              f"| {r['p50_ms_9_objects']:.1f} | {r['p50_ms_60_objects']:.1f} "
              f"| {r['commands_per_s']:.0f} | {r['em_iid']:.4f} | {r['f1_iid']:.4f} | {r['em_phrasing']:.4f} "
              f"| {r['f1_phrasing']:.4f} | {r['well_formed']:.4f} |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=2))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

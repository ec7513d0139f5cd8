"""Episodic memory speed and accuracy, side by side.

    python bench/memory.py [--checkpoint PATH] [--n 1000] [--out bench/results/memory.json]

Rows: batch-1 latency (one thread), batched `from_commands` throughput (two
threads), and exact match with constrained against unconstrained greedy
decoding, on the same iid test pairs in this one process.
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
from memory.dataset import write_splits  # noqa: E402
from memory.episodic import EpisodicMemory  # noqa: E402
from memory.scoring import evaluate  # noqa: E402
from memory.train import load_examples  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", type=Path, default=DEFAULT_CHECKPOINT)
    ap.add_argument("--data", type=Path, default=ROOT / "data")
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "memory.json")
    args = ap.parse_args()
    if not (args.data / "test.tsv").exists():
        write_splits(args.data)
    mem = EpisodicMemory.load(args.checkpoint)
    examples = load_examples(args.data / "test.tsv", args.n)
    pairs = [(e.command, list(e.objects)) for e in examples]
    rows: list[dict[str, Any]] = []

    torch.set_num_threads(1)
    for c, o in pairs[:20]:
        mem.from_command(c, o)
    lat = []
    for c, o in pairs[:300]:
        t = time.perf_counter()
        mem.from_command(c, o)
        lat.append(time.perf_counter() - t)
    lat.sort()
    rows.append({"what": "batch-1 latency, 1 thread", "p50_ms": statistics.median(lat) * 1000,
                 "p95_ms": lat[int(0.95 * len(lat))] * 1000})

    torch.set_num_threads(2)
    t = time.perf_counter()
    mem.from_commands(pairs)
    rows.append({"what": f"from_commands x{len(pairs)}, 2 threads",
                 "commands_per_s": len(pairs) / (time.perf_counter() - t)})

    for constrained in (True, False):
        m = evaluate(mem.net, mem.vocab, examples, constrained=constrained)
        rows.append({"what": f"greedy, {'constrained' if constrained else 'unconstrained'}", "em": m["em"],
                     "f1": m["f1"], "well_formed": m["well_formed"]})

    for r in rows:
        print(" | ".join(f"{k}: {v:.4f}" if isinstance(v, float) else f"{k}: {v}" for k, v in r.items()))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"machine": platform.machine(), "python": platform.python_version(), "torch": torch.__version__,
            "n": len(pairs), "model": "GRU pointer seq2seq"}
    args.out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=2))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

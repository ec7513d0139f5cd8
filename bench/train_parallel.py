"""Training the memory's main phase in one process or data-parallel, side by side.

    python bench/train_parallel.py [--data data] [--limit 12000] [--epochs 1] [--out bench/results/train_parallel.json]

The same main-phase run (no later phases) twice, one after the other: one
process with two torch threads, then `torchrun` with two processes of one
thread each (DDP over gloo, `memory/train.py`).  Under DDP each process
trains its own batch and the gradients are averaged, so a step sees twice
the pairs and an epoch has half the steps: the validation EM after the same
epochs is part of the comparison, not only the time.
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "bench" / "results" / "train_parallel.json"


def run(label: str, launcher: list[str], data: Path, limit: int, epochs: int, out: Path) -> dict[str, Any]:
    cmd = [*launcher, "--data", str(data), "--limit", str(limit), "--epochs", str(epochs), "--hall-epochs", "0",
           "--user-epochs", "0", "--relevance-epochs", "0", "--user-relevance-epochs", "0", "--threads", "2",
           "--out", str(out)]
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    sys.path.insert(0, str(ROOT))
    from memory import checkpoint

    _, _, payload = checkpoint.load(out)
    main = [h for h in payload["metrics"]["history"] if h.get("phase") == "main"]
    ends = [h["elapsed_s"] for h in main]  # from the start of the main phase, each epoch's validation included
    return {"setup": label, "wall_s": round(wall, 1), "epochs": len(main),
            "epoch_s": [round(b - a, 1) for a, b in zip([0.0, *ends[:-1]], ends, strict=True)],
            "val_em": [round(h["val_em"], 4) for h in main], "world_size": payload["metrics"].get("world_size", 1)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=ROOT / "data")
    ap.add_argument("--limit", type=int, default=12000, help="training pairs read (a tenth are the validation slice)")
    ap.add_argument("--epochs", type=int, default=1)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    py = sys.executable
    torchrun = str(Path(py).with_name("torchrun"))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        rows.append(run("1 process, 2 threads", [py, "-m", "memory.train"], args.data, args.limit, args.epochs,
                        Path(tmp) / "one.pt"))
        rows.append(run("torchrun, 2 processes x 1 thread",
                        [torchrun, "--standalone", "--nproc_per_node", "2", "-m", "memory.train"],
                        args.data, args.limit, args.epochs, Path(tmp) / "ddp.pt"))
    print("| setup | wall | epoch times | val EM per epoch |\n|---|---:|---|---|")
    for r in rows:
        print(f"| {r['setup']} | {r['wall_s']} s | {', '.join(f'{s} s' for s in r['epoch_s'])} "
              f"| {', '.join(map(str, r['val_em']))} |")
    print(f"speed-up of the epochs: {sum(rows[0]['epoch_s']) / sum(rows[1]['epoch_s']):.2f}x")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"rows": rows, "limit": args.limit, "machine": platform.platform(),
                                    "python": platform.python_version()}, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Soak: many runs in one process through the Python API, watching for
leaks: threads, PyBullet clients and resident memory, after each run.

    python bench/soak.py [--runs 100] [--scenarios toys drinks ...] [--out bench/results/soak.json]

The memory is loaded once and handed to every run (as a batch runner
would); each run builds and closes its own robot, planners and tree.
Resident memory is read from /proc (Linux); the first runs warm caches
(torch, unified-planning's engines), so growth is measured from the end of
the warm-up run to the end.
"""

from __future__ import annotations

import argparse
import gc
import json
import sys
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pybullet as p  # noqa: E402

from bt_exec.api import run_scenario  # noqa: E402
from core.jobs import SWITCH_INTERVAL_S  # noqa: E402
from core.ports import MemoryPort  # noqa: E402

DEFAULT = ("toys", "drinks", "watering", "sprinkle_salt", "moved_bowl")
MAX_CLIENTS = 64  # connection ids probed (each Scene holds one; a run opens two)


def resident_mb() -> float:
    """This process's resident set (VmRSS), in MB."""
    for line in Path("/proc/self/status").read_text(encoding="utf-8").splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def pybullet_clients() -> int:
    """PyBullet connections open in this process."""
    return sum(1 for i in range(MAX_CLIENTS) if p.isConnected(physicsClientId=i))


def soak(runs: int, names: tuple[str, ...], memory: MemoryPort) -> dict[str, Any]:
    before = {"threads": threading.active_count(), "clients": pybullet_clients(), "rss_mb": round(resident_mb(), 1)}
    samples: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    for i in range(runs):
        name = names[i % len(names)]
        report = run_scenario(ROOT / "scenarios" / f"{name}.yaml", memory=memory)
        gc.collect()
        samples.append({"run": i, "scenario": name, "success": report.success, "threads": threading.active_count(),
                        "clients": pybullet_clients(), "rss_mb": round(resident_mb(), 1),
                        "wall_s": report.wall_time_s})
        print(f"[{i + 1}/{runs}] {name}: {'ok' if report.success else 'FAILED'}, threads {samples[-1]['threads']}, "
              f"clients {samples[-1]['clients']}, rss {samples[-1]['rss_mb']} MB", file=sys.stderr)
    warm = samples[0]
    return {
        "runs": runs, "scenarios": list(names), "wall_s": round(time.perf_counter() - t0, 1),
        "failed_runs": sum(not s["success"] for s in samples),
        "threads": {"before": before["threads"], "after_first": warm["threads"], "max": max(s["threads"] for s in samples),
                    "end": samples[-1]["threads"]},
        "pybullet_clients": {"before": before["clients"], "max": max(s["clients"] for s in samples),
                             "end": samples[-1]["clients"]},
        "rss_mb": {"before": before["rss_mb"], "after_first": warm["rss_mb"], "end": samples[-1]["rss_mb"],
                   "growth_after_first": round(samples[-1]["rss_mb"] - warm["rss_mb"], 1),
                   "max": max(s["rss_mb"] for s in samples)},
        "samples": samples,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--scenarios", nargs="*", default=list(DEFAULT))
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "soak.json")
    args = ap.parse_args(argv)
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    from memory.episodic import EpisodicMemory
    memory = EpisodicMemory.load()
    result = soak(args.runs, tuple(args.scenarios), memory)
    print("| runs | failed | threads before / max / end | PyBullet clients max / end | RSS MB after run 1 / end | "
          "RSS growth MB | wall s |")
    print("|---|---|---|---|---|---|---|")
    th, cl, rss = result["threads"], result["pybullet_clients"], result["rss_mb"]
    print(f"| {result['runs']} | {result['failed_runs']} | {th['before']} / {th['max']} / {th['end']} | "
          f"{cl['max']} / {cl['end']} | {rss['after_first']} / {rss['end']} | {rss['growth_after_first']} | "
          f"{result['wall_s']} |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The executive on the paper's three experiments, headless, side by side.

    python bench/executive.py [--out bench/results/executive.json]

Per experiment: wall time of the full run, sim time, tick rate, p50/p99
tick duration with and without a job in flight (memory, internal
simulation, repair, or OMPL for the arm), and the share of wall time spent
in memory, internal simulation, repair, motion planning, physics and
perception (worker time overlaps the ticks: shares need not add to 1).
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bt_exec.runner import ScenarioRunner  # noqa: E402
from bt_exec.scenario import load_scenario  # noqa: E402
from core.jobs import SWITCH_INTERVAL_S  # noqa: E402
from memory.episodic import EpisodicMemory  # noqa: E402

EXPERIMENTS = ("experiment1", "experiment2", "experiment3")
SHARES = ("memory", "internal simulation", "repair", "motion planning", "physics", "perception")


def run(name: str, memory: EpisodicMemory) -> dict[str, Any]:
    path = ROOT / "scenarios" / f"{name}.yaml"
    runner = ScenarioRunner(load_scenario(path), str(path), memory=memory)
    try:
        report = runner.run()
        checks = sorted(runner.ctx.worker.durations.get("internal simulation", []))
    finally:
        runner.close()
    check_ms = {"checks": len(checks), "p50": 1000 * checks[len(checks) // 2] if checks else 0.0,
                "p95": 1000 * checks[min(len(checks) - 1, int(0.95 * len(checks)))] if checks else 0.0}
    return {"check_ms": check_ms, "scenario": report.scenario, "success": report.success, "wall_s": report.wall_time_s,
            "sim_s": report.sim_time_s, "ticks": report.ticks, "tick_rate_hz": report.ticks / report.wall_time_s,
            "tick_ms": report.tick_ms, "time_share": report.time_share,
            "behaviours": len(report.behaviours_executed), "repairs": len(report.repairs)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "executive.json")
    args = ap.parse_args()
    sys.setswitchinterval(SWITCH_INTERVAL_S)  # what bt-exec sets for its process (the library never does)
    memory = EpisodicMemory.load()
    rows = {name: run(name, memory) for name in EXPERIMENTS}
    print("| experiment | ok | wall s | sim s | ticks/s | p50 ms | p99 ms | p50 ms (job) | p99 ms (job) | "
          "checks | check p50 ms | check p95 ms | " + " | ".join(SHARES) + " |")
    print("|---" * (12 + len(SHARES)) + "|")
    for name, r in rows.items():
        t = r["tick_ms"]
        shares = " | ".join(f"{100 * r['time_share'].get(k, 0.0):.1f}%" for k in SHARES)
        print(f"| {name} | {'yes' if r['success'] else 'NO'} | {r['wall_s']:.1f} | {r['sim_s']:.1f} | "
              f"{r['tick_rate_hz']:.0f} | {t['p50_idle']:.2f} | {t['p99_idle']:.2f} | {t['p50_job_in_flight']:.2f} | "
              f"{t['p99_job_in_flight']:.2f} | {r['check_ms']['checks']} | {r['check_ms']['p50']:.1f} | "
              f"{r['check_ms']['p95']:.1f} | {shares} |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"machine": platform.platform(), "python": platform.python_version(),
                                    "experiments": rows}, indent=1))
    print(f"wrote {args.out.relative_to(ROOT) if args.out.is_relative_to(ROOT) else args.out}")


if __name__ == "__main__":
    main()

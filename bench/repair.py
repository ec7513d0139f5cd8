"""Repair latency and plan length, engine against engine, as problems grow.

    python bench/repair.py [--repeats 5] [--quick] [--out bench/results/repair.json]

Cases: the paper's three failure worlds (scenarios/worlds), then one
dimension at a time from a base of 1 obstruction, 2 places, 10 objects:
obstructions 1-20, places 2-6 (the milk at the farthest table), objects
10-120 (clutter spread over the tables).  Every engine runs every case in
this one process: cold (domain parse and grounding included: the domain
cache is cleared first) and warm (median of the repeats).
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

from core.catalogue import catalogue  # noqa: E402
from core.language import Behaviour, parse_behaviour  # noqa: E402
from core.world import World  # noqa: E402
from core.yamlio import load_yaml  # noqa: E402
from planning.domain import load_domain  # noqa: E402
from planning.repair import RepairPlanner  # noqa: E402

ENGINES = {"pyperplan": "pyperplan EHS+hFF", "pyperplan-gbf": "pyperplan GBFS+hFF", "fast-downward": "Fast Downward"}
BLOCKERS = [n for c in ("shaker", "squeezer", "drink", "sauce", "toy") for n in catalogue()[c]]
CLUTTER = list(dict.fromkeys(n for c, names in catalogue().items() if c != "place" for n in names))


def synthetic(obstructions: int, places: int, objects: int) -> tuple[World, Behaviour]:
    """The milk carton behind `obstructions` blockers at the farthest of
    `places` tables, among `objects` objects in all."""
    tables = ["table"] + [f"table {i}" for i in range(2, places + 1)]
    milk_at = tables[-1] if places > 2 else "table"
    cats = {n: c for c, names in catalogue().items() for n in names}
    objs: list[dict[str, Any]] = [{"name": "milk carton", "category": "milk", "on": milk_at}]
    blockers = BLOCKERS[:obstructions]
    objs += [{"name": n, "category": cats[n], "on": milk_at} for n in blockers]
    rest = [n for n in CLUTTER if n not in blockers and n != "milk carton"]
    for i, n in enumerate(rest[: max(0, objects - len(objs))]):
        objs.append({"name": n, "category": cats[n], "on": tables[i % len(tables)]})
    data = {"tables": tables, "robot": {"at": "table"}, "objects": objs,
            "obstructions": [{"blocker": b, "target": "milk carton"} for b in blockers]}
    return World.from_dict(data, "synthetic"), Behaviour("milk carton", "grasp", "milk carton")


def cases(quick: bool) -> list[tuple[str, str, World, Behaviour]]:
    out = []
    for name in ("obstruction", "other_table", "hands_full"):
        path = ROOT / "scenarios" / "worlds" / f"{name}.yaml"
        out.append(("paper", name, World.from_yaml(path, extra_keys=("behaviour",)),
                    parse_behaviour(load_yaml(path)["behaviour"])))
    grid = {"obstructions": [1, 2, 5, 10, 20], "places": [2, 4, 6], "objects": [10, 30, 60, 120]}
    if quick:
        grid = {"obstructions": [1, 5], "places": [2, 4], "objects": [10, 60]}
    for n in grid["obstructions"]:
        out.append(("obstructions", str(n), *synthetic(n, 2, max(10, n + 5))))
    for n in grid["places"]:
        out.append(("places", str(n), *synthetic(1, n, 10)))
    for n in grid["objects"]:
        out.append(("objects", str(n), *synthetic(1, 2, n)))
    return out


def run(repeats: int, quick: bool, timeout: float) -> list[dict[str, Any]]:
    rows = []
    for group, label, world, behaviour in cases(quick):
        for engine in ENGINES:
            load_domain.cache_clear()
            t = time.perf_counter()
            planner = RepairPlanner(engine, timeout=timeout)
            first = planner.repair(world, behaviour)
            cold = time.perf_counter() - t
            warm = [planner.repair(world, behaviour) for _ in range(repeats)]
            times = [r.time_s for r in warm]
            rows.append({
                "group": group, "case": label, "engine": engine, "status": str(first.status),
                "plan_length": len(first.plan) if first.plan is not None else None,
                "valid": first.valid, "cold_s": cold, "warm_median_s": statistics.median(times),
                "warm_min_s": min(times), "warm_max_s": max(times), "strategy": first.strategy,
            })
            print(f"  {group:>12} {label:>12} {engine:>14}: {rows[-1]['warm_median_s'] * 1000:8.1f} ms",
                  file=sys.stderr)
    return rows


def table(rows: list[dict[str, Any]]) -> str:
    head = f"| {'case':<26} | {'engine':<20} | {'status':<9} | {'len':>3} | {'cold ms':>8} | {'warm p50 ms':>11} |"
    lines = [head, "|" + "|".join("-" * (len(c)) for c in head.split("|")[1:-1]) + "|"]
    for r in rows:
        case = f"{r['group']} {r['case']}"
        plen = "-" if r["plan_length"] is None else str(r["plan_length"])
        lines.append(f"| {case:<26} | {ENGINES[r['engine']]:<20} | {r['status']:<9} | {plen:>3} | "
                     f"{r['cold_s'] * 1000:8.1f} | {r['warm_median_s'] * 1000:11.1f} |")
    return "\n".join(lines)


def winners(rows: list[dict[str, Any]]) -> str:
    by_case: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by_case.setdefault(f"{r['group']} {r['case']}", []).append(r)
    out = []
    for case, rs in by_case.items():
        solved = [r for r in rs if r["status"] == "repaired"] or rs
        best = min(solved, key=lambda r: r["warm_median_s"])
        out.append(f"{case}: {ENGINES[best['engine']]}")
    return "warm winner per case: " + "; ".join(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--timeout", type=float, default=10.0)
    ap.add_argument("--quick", action="store_true", help="a smaller grid")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "repair.json")
    args = ap.parse_args()
    rows = run(args.repeats, args.quick, args.timeout)
    print(table(rows))
    print()
    print(winners(rows))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"machine": platform.machine(), "python": platform.python_version(), "repeats": args.repeats,
            "timeout_s": args.timeout, "date": time.strftime("%Y-%m-%d")}
    args.out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=2))
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

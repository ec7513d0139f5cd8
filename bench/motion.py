"""Arm motion planning: OMPL planners against a baseline, on the same pick
queries, side by side in one process.

    python bench/motion.py [--queries 100] [--timeout 1.0] [--out bench/results/motion.json]

Queries: seeded table scenes (the paper's table, a tall target object at a
random reachable spot) with 0 to 8 clutter objects; the query is the arm
from its rest pose to the target's pre-grasp pose (IK with collision
checking, turned about the vertical as the executive does when the
straight-ahead pose has no solution).  Every planner gets the same scenes, starts and goals, through
the same closures (`sample_fn`, `distance_fn`, `extend_fn`, `collision_fn`).
Baseline: `birrt` of the pybullet-planning package when it is installed
(`pip install pybullet-planning`), otherwise the plain RRT-Connect below.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core.jobs import SWITCH_INTERVAL_S  # noqa: E402
from core.world import Hand, World  # noqa: E402
from robot.geometry import grasp_for  # noqa: E402
from robot.kinematics import first_goal  # noqa: E402
from robot.motion import (  # noqa: E402
    CollisionCounter,
    OmplPlanner,
    get_collision_fn,
    get_distance_fn,
    get_extend_fn,
    get_sample_fn,
)
from robot.primitive_planning import TURNS, turned  # noqa: E402
from robot.scene import Scene  # noqa: E402

TARGETS = [("milk carton", "milk"), ("cereal box", "cereal"), ("blue bottle", "container"), ("orange juice", "drink"),
           ("ketchup", "squeezer"), ("soy sauce", "sauce"), ("red sprinkler", "sprinkler"), ("pepper", "shaker")]
CLUTTER = [("salt", "shaker"), ("sugar", "shaker"), ("red cup", "container"), ("green bowl", "bowl"), ("bagel", "bread"),
           ("red arc toy", "toy"), ("coke", "drink"), ("mayonnaise", "squeezer"), ("chili sauce", "sauce"),
           ("yellow pot", "pot"), ("white plate", "plate"), ("sprite", "drink")]
Path_ = list[np.ndarray]


def scene_for(seed: int, clutter: int) -> tuple[World, str]:
    """A table with a target and `clutter` other objects at free spots."""
    rng = np.random.default_rng(seed)
    target, tcat = TARGETS[seed % len(TARGETS)]
    spots: list[tuple[float, float]] = []

    def spot(r: float) -> tuple[float, float]:
        for _ in range(500):
            xy = (float(rng.uniform(0.46, 0.66)), float(rng.uniform(-0.48, 0.48)))
            if all(math.dist(xy, s) > r + 0.065 for s in spots):
                spots.append(xy)
                return xy
        raise RuntimeError("table full")

    objects = [{"name": target, "category": tcat, "on": "table", "position": [*spot(0.05), 0.8]}]
    for name, cat in [c for c in CLUTTER if c[0] != target][:clutter]:
        objects.append({"name": name, "category": cat, "on": "table", "position": [*spot(0.06), 0.8]})
    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": objects})
    return w, target


def plain_rrt_connect(start: np.ndarray, goal: np.ndarray, distance_fn: Callable[..., float],
                      sample_fn: Callable[[], np.ndarray], extend_fn: Callable[..., Any],
                      collision_fn: Callable[[np.ndarray], bool], max_time: float) -> Path_ | None:
    """The textbook bidirectional RRT-Connect, for when pybullet-planning is absent."""
    t0 = time.perf_counter()
    trees: list[list[tuple[np.ndarray, int]]] = [[(start, -1)], [(goal, -1)]]

    def nearest(tree: list[tuple[np.ndarray, int]], q: np.ndarray) -> int:
        return min(range(len(tree)), key=lambda i: distance_fn(tree[i][0], q))

    def grow(tree: list[tuple[np.ndarray, int]], q: np.ndarray) -> int | None:
        i = nearest(tree, q)
        last = None
        for step in extend_fn(tree[i][0], q):
            if collision_fn(step):
                break
            tree.append((step, i if last is None else last))
            last = len(tree) - 1
        return last

    def trace(tree: list[tuple[np.ndarray, int]], i: int) -> Path_:
        out = []
        while i != -1:
            out.append(tree[i][0])
            i = tree[i][1]
        return out

    a, b = 0, 1
    while time.perf_counter() - t0 < max_time:
        q = sample_fn()
        i = grow(trees[a], q)
        if i is not None:
            j = grow(trees[b], trees[a][i][0])
            if j is not None and distance_fn(trees[b][j][0], trees[a][i][0]) < 1e-6:
                pa, pb = trace(trees[a], i), trace(trees[b], j)
                path = pa[::-1] + pb[1:] if a == 0 else pb[::-1] + pa[1:]
                return path
        a, b = b, a
    return None


def baseline() -> tuple[str, Callable[..., Path_ | None]]:
    try:
        from pybullet_planning.motion_planners import birrt  # type: ignore[import-not-found,import-untyped,unused-ignore]
    except ImportError:
        return "plain RRT-Connect (bench)", plain_rrt_connect

    def run(start: np.ndarray, goal: np.ndarray, distance_fn: Any, sample_fn: Any, extend_fn: Any,
            collision_fn: Any, max_time: float) -> Path_ | None:
        path = birrt(start, goal, distance_fn, sample_fn, extend_fn, lambda q, **_: collision_fn(q),
                     max_time=max_time, restarts=2, smooth=50)
        if path is None:
            return None
        out = [np.asarray(q) for q in path]
        # its straight line leaves the start out (extend_fn's first point is one step on): put it back, so
        # that path lengths compare
        return out if np.allclose(out[0], start) else [np.asarray(start), *out]
    return "pybullet-planning birrt", run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--queries", type=int, default=100)
    ap.add_argument("--timeout", type=float, default=1.0)
    ap.add_argument("--planners", default="RRTConnect,BKPIECE1,RRT",
                    help="OMPL planners, each straight line first with the rope shortcut (the defaults); "
                         "RRTConnect also as it was before (no straight line, full simplifier) and with each smoothing")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "motion.json")
    args = ap.parse_args()
    sys.setswitchinterval(SWITCH_INTERVAL_S)  # what bt-exec sets for its process (the library never does)
    base_name, base_fn = baseline()
    variants = planners(args.planners.split(","))
    rows: dict[str, list[dict[str, Any]]] = {n: [] for n in [*variants, base_name]}
    infeasible = 0
    check_rate: list[float] = []
    for qi in range(args.queries):
        w, target = scene_for(qi, qi % 9)
        scene = Scene(w, planning=True)
        try:
            hand: Hand = "right" if scene.position(target)[1] < 0 else "left"
            arm = scene.robot.arms[hand]
            start = arm.rest.copy()
            free = get_collision_fn(scene, hand)
            g = grasp_for(scene, target)
            # the goal as the executive picks it (robot/primitive_planning.py)
            goal = first_goal(scene.robot, hand, ((g.pre, g.orn if turn == 0.0 else turned(g.orn, turn)) for turn in TURNS),
                              seeds=10, collision_fn=free, seed_q=start, seed=qi)
            if goal is None or free(start):
                infeasible += 1
                continue
            rng = np.random.default_rng(1000 + qi)
            probe = CollisionCounter()
            probe_fn = get_collision_fn(scene, hand, counter=probe)
            sample = get_sample_fn(scene, hand, rng)
            t0 = time.perf_counter()
            for _ in range(300):
                probe_fn(sample())
            check_rate.append(300 / (time.perf_counter() - t0))
            blocked = any(free(q) for q in get_extend_fn(0.05)(start, goal))  # the straight line is not free
            for name in [*variants, base_name]:
                counter = CollisionCounter()
                collision_fn = get_collision_fn(scene, hand, counter=counter)
                t0 = time.perf_counter()
                if name == base_name:
                    path = base_fn(start, goal, get_distance_fn(), get_sample_fn(scene, hand, rng), get_extend_fn(0.05),
                                   collision_fn, args.timeout)
                else:
                    path, _ = variants[name].plan(start, goal, arm.lower, arm.upper, collision_fn,
                                                  timeout=args.timeout, seed=qi + 1)
                    path = path or None
                elapsed = time.perf_counter() - t0
                length = float(sum(np.linalg.norm(b - a) for a, b in itertools.pairwise(path))) if path else 0.0
                rows[name].append({"query": qi, "clutter": qi % 9, "blocked_line": blocked,
                                   "solved": path is not None, "time_s": elapsed,
                                   "length_rad": length, "checks": counter.checks})
        finally:
            scene.close()
    summary = {name: summarise(r) for name, r in rows.items()}
    print_table(summary, infeasible, args.queries, statistics.median(check_rate) if check_rate else 0.0)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({
        "machine": platform.platform(), "python": platform.python_version(), "queries": args.queries,
        "infeasible_queries": infeasible, "timeout_s": args.timeout,
        "collision_checks_per_s": statistics.median(check_rate) if check_rate else 0.0,
        "planners": summary, "runs": rows}, indent=1))
    print(f"wrote {args.out.relative_to(ROOT) if args.out.is_relative_to(ROOT) else args.out}")


def planners(names: list[str]) -> dict[str, OmplPlanner]:
    """The OMPL rows: RRTConnect before and with each smoothing, then each planner as shipped."""
    out = {"RRTConnect, before (no straight line, full simplifier)":
           OmplPlanner("RRTConnect", direct_first=False, smoothing="simplify"),
           "RRTConnect, straight line, full simplifier": OmplPlanner("RRTConnect", smoothing="simplify"),
           "RRTConnect, straight line, no smoothing": OmplPlanner("RRTConnect", smoothing="none")}
    for name in names:
        out[f"{name} (shipped: straight line, rope shortcut)"] = OmplPlanner(name)
    return out


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Over every feasible query, and over those whose straight line is blocked (where the planner plans)."""
    return {**stats(rows), "blocked_line": stats([r for r in rows if r["blocked_line"]])}


def stats(rows: list[dict[str, Any]]) -> dict[str, float]:
    solved = [r for r in rows if r["solved"]]
    times = sorted(r["time_s"] for r in solved) or [float("nan")]
    checks = sum(r["checks"] for r in rows)
    total = sum(r["time_s"] for r in rows)
    return {
        "feasible_queries": len(rows),
        "success_rate": len(solved) / len(rows) if rows else 0.0,
        "median_time_ms": 1000 * statistics.median(times),
        "p95_time_ms": 1000 * times[min(len(times) - 1, int(0.95 * len(times)))],
        "median_length_rad": statistics.median(r["length_rad"] for r in solved) if solved else float("nan"),
        "checks_per_s_in_planner": checks / total if total else 0.0,
    }


def print_table(summary: dict[str, dict[str, Any]], infeasible: int, queries: int, rate: float) -> None:
    some = next(iter(summary.values()))
    print(f"{queries} pick queries ({infeasible} without a collision-free IK goal, left out; "
          f"{some['blocked_line']['feasible_queries']} of {some['feasible_queries']} with the straight line blocked); "
          f"raw collision checks: {rate:,.0f}/s")
    head = (f"| {'planner':<56} | success | median ms | p95 ms | path rad | checks/s "
            f"| blocked: success | median ms | p95 ms | path rad |")
    print(head)
    print("|" + "|".join("-" * (len(c)) for c in head.split("|")[1:-1]) + "|")
    for name, s in summary.items():
        k = s["blocked_line"]
        print(f"| {name:<56} | {100 * s['success_rate']:6.1f}% | {s['median_time_ms']:9.1f} | {s['p95_time_ms']:6.1f} "
              f"| {s['median_length_rad']:8.2f} | {s['checks_per_s_in_planner']:8,.0f} "
              f"| {100 * k['success_rate']:15.1f}% | {k['median_time_ms']:9.1f} | {k['p95_time_ms']:6.1f} "
              f"| {k['median_length_rad']:8.2f} |")


if __name__ == "__main__":
    main()

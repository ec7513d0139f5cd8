"""`bt-exec batch` throughput: the same runs with 1 and with 2 workers (and
more with --workers), side by side in one process, on a local Ray.

    python bench/batch.py [--workers 1 2] [--seeds 0-9] [--scenarios unreachable missing_object ...]
                          [--out bench/results/batch.json]

Per configuration: wall time, Ray start-up (until every worker has loaded
the memory), runs per minute, and whether every run's result (success,
failure class, sim time, and its whole event log but for the repair
planner's wall time) is the same as in the first configuration.
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bt_exec import batch  # noqa: E402

SCENARIOS = ("unreachable", "missing_object", "sprinkle_salt", "drinks")


def _events(path: Path) -> list[dict[str, Any]]:
    rows = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]
    for r in rows:
        r.pop("time_s", None)  # the repair planner's wall time
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--seeds", default="0-9")
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "batch.json")
    args = ap.parse_args()
    paths = [ROOT / "scenarios" / f"{s}.yaml" for s in args.scenarios]
    runs = batch.plan(paths, batch.parse_seeds(args.seeds))
    work = Path(tempfile.mkdtemp(prefix="bt-exec-batch-bench-"))
    rows: list[dict[str, Any]] = []
    first: Path | None = None
    try:
        for n in args.workers:
            folder = work / f"workers{n}"
            summary = batch.run_batch(runs, folder, workers=n, progress=sys.stderr.isatty())
            t = summary["totals"]
            same = None
            if first is not None:
                same = sum(
                    a == b and _events(first / r.run_dir / "events.jsonl") == _events(folder / r.run_dir / "events.jsonl")
                    for r, a, b in zip(runs, _results(first), _results(folder), strict=True))
            else:
                first = folder
            rows.append({"workers": n, "runs": t["runs"], "passed": t["passed"], "wall_s": t["wall_s"],
                         "startup_s": t["startup_s"], "runs_per_min": t["runs_per_min"],
                         "runs_per_min_after_startup": round(60 * t["runs"] / (t["wall_s"] - t["startup_s"]), 3),
                         "same_as_first": same})
        base = rows[0]["runs_per_min"]
        print("| workers | runs | passed | wall s | start-up s | runs/min | speed-up | runs/min after start-up | "
              "same results as 1 worker |")
        print("|---:|---:|---:|---:|---:|---:|---:|---:|---|")
        for r in rows:
            r["speedup"] = round(r["runs_per_min"] / base, 3)
            same = "(baseline)" if r["same_as_first"] is None else f"{r['same_as_first']}/{r['runs']}"
            print(f"| {r['workers']} | {r['runs']} | {r['passed']} | {r['wall_s']:.1f} | {r['startup_s']:.1f} | "
                  f"{r['runs_per_min']:.1f} | {r['speedup']:.2f}x | {r['runs_per_min_after_startup']:.1f} | {same} |")
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"machine": platform.platform(), "python": platform.python_version(),
                                        "scenarios": args.scenarios, "seeds": args.seeds, "rows": rows}, indent=1))
        print(f"wrote {args.out.relative_to(ROOT) if args.out.is_relative_to(ROOT) else args.out}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _results(folder: Path) -> list[tuple[Any, ...]]:
    summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    return [(r["success"], r["failure_class"], r["sim_time_s"]) for r in summary["runs"]]


if __name__ == "__main__":
    main()

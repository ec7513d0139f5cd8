"""Random layouts as a benchmark: for each task family (the memory's seven and
the user-behaviour variants of Experiments 1-3), random valid layouts run
headless with the expectations of that family's task, and each failed run
gets one class.

    python bench/layouts.py [--families toys,watering,...] [--per-family 50] [--workers 2]
                            [--wall-limit 300] [--budget S] [--runs DIR] [--out bench/results/layouts.json]
    python bench/layouts.py --family toys --index 7 --write /tmp/toys_7.yaml   (one layout as a scenario file)
    bt-exec run /tmp/toys_7.yaml                                               (which reruns it alone)
    python bench/layouts.py --family toys --index 7                            (or run it here: its row)

Layout i of family f comes from `random.Random(crc32("f/i") * 1000 + attempt)`,
the same on every machine.  A draw stands the family's objects (2-5 toys,
1-4 pots, ...) and 0-3 of unrelated clutter (`memory.dataset.CLUTTER`: what
cannot change the family's plan) `GAP` apart where both arms reach from the
stand pose (boxes and appliances just beyond, as the shipped scenarios have
them), sometimes with a second table.  It counts when `check_scenario`
builds it with nothing out of reach; else the next attempt is drawn.  The
expectations are the task's end state: each toy in its box, the pots named
watered and no other, the bread toasted on the plate, ...

A run has a wall limit (SIGALRM in its worker ends it as Ctrl-C would, the
report written; a worker stuck past it is killed).  A failed run's class:

- memory: its plan or inferred intention is not the contract's (`memory.rules`)
  for the objects it was given, or a memory job raised;
- internal simulation: a check raised;
- repair: "no executable behaviour" where the check found a symbolic reason
  (obstructed, other table, no free hand) and repair no way, or repair raised;
- motion: no arm path or pose, in a check or an execution;
- execution: a skill failed otherwise, the user was recognised wrongly, or
  everything ran and the end state is still not the task's;
- timeout: the sim time limit or the wall limit.

A crash counts for the package it raised in.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import multiprocessing
import platform
import signal
import sys
import tempfile
import threading
import time
import traceback
from collections import Counter
from collections.abc import Iterator
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from pathlib import Path
from types import FrameType
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.layout_families import FAMILIES, Layout, draw, rerun, write  # noqa: E402
from bt_exec import batch  # noqa: E402
from core.errors import InputError  # noqa: E402
from core.language import parse_behaviour, user_first  # noqa: E402
from core.ports import MemoryPort  # noqa: E402
from memory.rules import plan_for  # noqa: E402

CLASSES = ("memory", "internal simulation", "repair", "motion", "execution", "timeout")
TARGET = 0.98
WALL_S, HARD_GRACE_S = 300.0, 120.0  # a run's wall limit; past it and this, its worker is killed
MOTION_KINDS = ("no path", "unreachable")
REASON_CHARS = 600  # of a failed run's reason line (a reason lists every hand and base pose tried)


# -- classes -------------------------------------------------------------------
def classify(layout: Layout, report: dict[str, Any], events: list[dict[str, Any]]) -> tuple[str, str]:
    """A failed run's class and its reason line, from its report and events."""
    memory = _memory_fault(layout, events)
    if memory is not None:
        return memory
    job = next((e for e in events if e["kind"] == "failed" and e.get("job")), None)
    if job is not None:
        return {"memory": "memory", "repair": "repair"}.get(job["job"], "internal simulation"), job["text"]
    stops = [i for i, e in enumerate(events) if e["kind"] == "stopped"]
    failed = [f"{e['expectation']}: {e['detail']}" for e in sorted(report["expectations"], key=lambda e: e.get(
        "check") != "nothing lost") if not e["ok"]] or ["failed"]  # what was lost first, the time limit last
    if batch.failure_class(report, bool(stops)) in ("timed out", "interrupted"):
        started = [e["text"] for e in events if e["kind"] == "started"]
        return "timeout", failed[-1] + (f" (last started: {started[-1]})" if started else "")
    if stops:  # what made the behaviour it stopped at fail last
        stop = events[stops[0]]
        last = next((e for e in reversed(events[:stops[0]]) if e.get("behaviour") == stop["behaviour"]
                     and (e["kind"] == "failed" or (e["kind"] == "verdict" and not e["executable"]))), None)
        reason = (last or {}).get("reason") or {}
        text = f"{stop['text']} ({reason.get('message', 'no failure before it')})"
        if reason.get("kind") in MOTION_KINDS:
            return "motion", text
        if last is not None and last["kind"] == "failed":
            return "execution", text
        return ("internal simulation" if "internal simulator raised" in reason.get("message", "") else "repair"), text
    fails = [e for e in events if e["kind"] == "failed" and e.get("reason")]
    if fails and fails[-1]["reason"]["kind"] in MOTION_KINDS:
        return "motion", f"{failed[0]} (after {fails[-1]['text']})"
    return "execution", failed[0]


def _memory_fault(layout: Layout, events: list[dict[str, Any]]) -> tuple[str, str] | None:
    """Where the memory's answer is not the contract's plan for the objects it was given."""
    commands = [e for e in events if e["kind"] == "command"]
    names = commands[0]["objects"] if commands else list(layout.scenario.world.names)
    for q in layout.queries:
        got = next((e for e in events if e["kind"] == "sequence" and e.get("source") == q.source), None)
        if got is None:
            said = [e["text"] for e in events if e["kind"] == "sequence" and "source" not in e]
            if said or (q.source == "command" and commands):
                return "memory", f"no {q.source} plan: {said[0] if said else 'none'}"
            continue  # never asked (the run ended first, the user's turn never did)
        prefix = [parse_behaviour(" ".join(b)) for b in got.get("user", [])]
        # the user's objects first, as the executive asks (bt_exec.tree.turn_taking)
        plan = [list(b) for b in plan_for(q.family, user_first(names, [prefix]), q.intent)]
        if plan[:len(prefix)] != got.get("user", []):
            return "execution", "recognised: " + ", ".join(map(str, prefix))
        if got["behaviours"] != plan[len(prefix):]:
            return "memory", f"{got['text'][:300]}; the contract: " + ", ".join(" ".join(b) for b in plan[len(prefix):])[:300]
    return None


def _crash_class(exc: BaseException) -> str:
    """A crash's class: the first of these packages among the frames it raised through."""
    files = {str(Path(f.filename).resolve().relative_to(ROOT)) for f in traceback.extract_tb(exc.__traceback__)
             if Path(f.filename).resolve().is_relative_to(ROOT)}
    for cls, test in (("memory", lambda f: f.startswith("memory/")),
                      ("internal simulation", lambda f: f == "planning/internal_sim.py"),
                      ("repair", lambda f: f.startswith("planning/")),
                      ("motion", lambda f: f in ("robot/motion.py", "robot/kinematics.py"))):
        if any(map(test, files)):
            return cls
    return "execution"


# -- running -------------------------------------------------------------------
_rang = False


def _ring(signum: int, frame: FrameType | None) -> None:
    """The wall limit: the run ends as by Ctrl-C (the runner writes its report, then re-raises)."""
    global _rang
    _rang = True
    raise KeyboardInterrupt


def run_layout(family: str, index: int, memory: MemoryPort, *, wall_s: float = WALL_S,
               keep: Path | None = None) -> dict[str, Any]:
    """One layout, drawn and run to its end or its wall limit: its row."""
    from bt_exec.runner import ScenarioRunner

    global _rang
    t0, alarm = time.perf_counter(), threading.current_thread() is threading.main_thread()  # where signals go
    row: dict[str, Any] = {"family": family, "index": index, "success": False, "failure_class": None, "reason": "",
                           "wall_s": 0.0, "sim_s": 0.0}
    with tempfile.TemporaryDirectory(prefix="bt-exec-layout-") as tmp:
        folder = keep / family / str(index) if keep is not None else Path(tmp)
        try:
            layout = draw(family, index)
            runner = ScenarioRunner(layout.scenario, f"<layout {family} {index}>", memory=memory, out=folder)
            _rang, before = False, signal.getsignal(signal.SIGALRM)
            try:
                if alarm:
                    signal.signal(signal.SIGALRM, _ring)
                    signal.setitimer(signal.ITIMER_REAL, wall_s)
                runner.run()
            except KeyboardInterrupt:
                if not _rang:
                    raise
            finally:
                if alarm:
                    signal.setitimer(signal.ITIMER_REAL, 0)
                    signal.signal(signal.SIGALRM, before)
                runner.close()
            report = json.loads((folder / "report.json").read_text(encoding="utf-8"))
            events = [json.loads(line) for line in (folder / "events.jsonl").read_text(encoding="utf-8").splitlines()]
            row |= {"success": bool(report["success"]), "sim_s": report["sim_time_s"]}
            if not row["success"]:
                row["failure_class"], row["reason"] = classify(layout, report, events)
                row["reason"] = f"over the wall limit of {wall_s:g} s; " * _rang + row["reason"]
        except InputError as exc:  # no layout in TRIES draws: the benchmark's fault, not the robot's
            row["failure_class"], row["reason"] = "no layout", str(exc)
        except Exception as exc:  # a crash is a finding, and the batch goes on
            row["failure_class"], row["reason"] = _crash_class(exc), f"{type(exc).__name__}: {exc}"
    return row | {"reason": row["reason"][:REASON_CHARS], "wall_s": round(time.perf_counter() - t0, 2)}


def _serve(conn: Connection, wall_s: float, keep: Path | None) -> None:
    """A worker: what the CLI sets for its process, the memory loaded once, then layouts until None."""
    import torch

    from bt_exec.backends import load_memory
    from core.jobs import SWITCH_INTERVAL_S

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C stops the parent, which ends the workers
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    torch.set_num_threads(1)
    memory = load_memory()
    while (task := conn.recv()) is not None:
        conn.send(run_layout(task[0], task[1], memory, wall_s=wall_s, keep=keep))


def run_many(tasks: list[tuple[str, int]], workers: int, wall_s: float, keep: Path | None = None) -> Iterator[dict[str, Any]]:
    """Rows as the runs finish on `workers` processes; one that dies or
    outlives a run's wall limit (stuck outside Python) is replaced."""
    ctx = multiprocessing.get_context("spawn")
    todo = list(tasks)
    busy: dict[Connection, tuple[BaseProcess, tuple[str, int], float]] = {}  # what each worker runs, since when

    def start() -> tuple[BaseProcess, Connection]:
        mine, theirs = ctx.Pipe()
        proc = ctx.Process(target=_serve, args=(theirs, wall_s, keep), daemon=True)
        proc.start()
        theirs.close()
        return proc, mine

    def lost(conn: Connection, cls: str, reason: str) -> dict[str, Any]:
        proc, (family, index), t0 = busy.pop(conn)
        proc.kill()
        proc.join()
        idle.append(start())
        return {"family": family, "index": index, "success": False, "failure_class": cls, "reason": reason,
                "wall_s": round(time.monotonic() - t0, 2), "sim_s": 0.0}

    idle = [start() for _ in range(min(workers, len(todo)))]
    try:
        while todo or busy:
            while idle and todo:
                proc, conn = idle.pop()
                conn.send(todo[0])
                busy[conn] = (proc, todo.pop(0), time.monotonic())
            for ready in wait(list(busy), timeout=5.0):
                assert isinstance(ready, Connection)
                try:
                    row = ready.recv()
                    idle.append((busy.pop(ready)[0], ready))
                except EOFError:
                    busy[ready][0].join(timeout=10)
                    row = lost(ready, "execution", f"the worker died (exit code {busy[ready][0].exitcode})")
                yield row
            for conn, (_, _, t0) in list(busy.items()):
                if time.monotonic() - t0 > wall_s + HARD_GRACE_S:
                    yield lost(conn, "timeout", f"no answer {wall_s + HARD_GRACE_S:.0f} s after it started: killed")
    finally:
        for proc, _, _ in busy.values():
            proc.kill()
        for _, conn in idle:
            with contextlib.suppress(OSError):  # a worker gone already
                conn.send(None)
        for proc in [p for p, _ in idle] + [p for p, _, _ in busy.values()]:
            proc.join(timeout=30)


def summarize(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for r in rows:
        f = out.setdefault(r["family"], {"runs": 0, "success": 0, "failures": Counter()})
        f["runs"] += 1
        f["success"] += bool(r["success"])
        f["failures"].update([r["failure_class"]] * (not r["success"]))
    return {k: v | {"failures": dict(v["failures"].most_common())} for k, v in out.items()}


def table(families: dict[str, dict[str, Any]]) -> str:
    cols = [*CLASSES, *sorted({c for f in families.values() for c in f["failures"]} - set(CLASSES))]
    lines = ["| family | runs | success | rate | " + " | ".join(cols) + " |", "|---|" + "---:|" * (3 + len(cols))]
    lines += [f"| {name} | {f['runs']} | {f['success']} | {100 * f['success'] / f['runs']:.0f} % | "
              + " | ".join(str(f["failures"].get(c, 0)) for c in cols) + " |" for name, f in families.items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--families", default=",".join(FAMILIES), help="comma-separated (default: all)")
    ap.add_argument("--per-family", type=int, default=50)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--wall-limit", type=float, default=WALL_S, help="wall seconds per run")
    ap.add_argument("--budget", type=float, default=0.0,
                    help="wall seconds for the whole benchmark: no run starts after it (default 0: no limit); "
                         "runs go index by index across the families, so a cut keeps them even")
    ap.add_argument("--runs", type=Path, help="keep each run's folder as DIR/<family>/<index>")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "layouts.json")
    ap.add_argument("--family", help="one layout (with --index): written with --write, else run here")
    ap.add_argument("--index", type=int)
    ap.add_argument("--write", type=Path, help="write the layout as a scenario file; run nothing")
    ap.add_argument("--again", type=Path, metavar="RESULTS",
                    help="run only the layouts that failed in RESULTS (a results file of this benchmark)")
    ap.add_argument("--rest", type=Path, metavar="RESULTS",
                    help="run the layouts RESULTS lacks (a run cut by --budget) and write them with RESULTS' own")
    args = ap.parse_args(argv)
    names = [f.strip() for f in (args.family or args.families).split(",") if f.strip()]
    if unknown := [f for f in names if f not in FAMILIES]:
        ap.error(f"unknown families {', '.join(unknown)}; expected some of {', '.join(FAMILIES)}")
    if args.family is not None or args.index is not None or args.write is not None:
        if args.family is None or args.index is None or args.index < 0:
            ap.error("--family and --index (0 or more) go together, with --write or alone")
        if args.write is not None:
            write(draw(args.family, args.index), args.write)
            print(f"wrote {args.write}; run it: bt-exec run {args.write}")
            return 0
        from bt_exec.backends import load_memory
        from core.jobs import SWITCH_INTERVAL_S

        sys.setswitchinterval(SWITCH_INTERVAL_S)
        row = run_layout(args.family, args.index, load_memory(), wall_s=args.wall_limit, keep=args.runs)
        print(json.dumps(row))
        return 0 if row["success"] else 1
    if args.per_family < 1 or args.workers < 1:
        ap.error("expected --per-family and --workers of 1 or more")
    tasks, t0, rows = [(f, i) for i in range(args.per_family) for f in names], time.perf_counter(), []
    if args.again is not None and args.rest is not None:
        ap.error("--again and --rest do not go together")
    kept: list[dict[str, Any]] = []
    for flag, path in (("--again", args.again), ("--rest", args.rest)):
        if path is None:
            continue
        try:
            before = json.loads(path.read_text(encoding="utf-8"))["runs"]
            done = {(r["family"], int(r["index"])) for r in before}
        except (OSError, ValueError, KeyError, TypeError) as exc:
            ap.error(f"{flag} {path}: expected a results file of this benchmark ({exc})")
        if flag == "--again":
            tasks = [(r["family"], int(r["index"])) for r in before if not r["success"] and r["family"] in names]
        else:  # the rows it has stay as they are, each counted once
            kept = [r for r in before if r["family"] in names and int(r["index"]) < args.per_family]
            tasks = [t for t in tasks if t not in done]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    partial = args.out.with_suffix(".partial.jsonl")  # each row as it comes: an interrupted run keeps them
    with partial.open("w", encoding="utf-8") as sink:
        for row in run_many(tasks, args.workers, args.wall_limit, args.runs):
            rows.append(row)
            sink.write(json.dumps(row) + "\n")
            sink.flush()
            ok = "ok" if row["success"] else f"{row['failure_class']}: {row['reason']}"
            print(f"[{len(rows)}/{len(tasks)}] {row['family']} {row['index']} ({row['wall_s']:.0f} s): {ok}", file=sys.stderr)
            if args.budget and time.perf_counter() - t0 > args.budget:
                print(f"the budget of {args.budget:.0f} s is spent: {len(rows)} of {len(tasks)} runs", file=sys.stderr)
                break
    partial.unlink()
    rows += kept
    rows.sort(key=lambda r: (names.index(r["family"]), r["index"]))
    families = summarize(rows)
    print(table(families))
    for r in (r for r in rows if not r["success"]):
        print(f"- {r['family']} {r['index']}: {r['failure_class']}: {r['reason']}\n  {rerun(r['family'], r['index'])}")
    args.out.write_text(json.dumps({
        "machine": platform.platform(), "python": platform.python_version(), "cpus": multiprocessing.cpu_count(),
        "workers": args.workers, "per_family": args.per_family, "runs_done": len(rows), "runs_asked": len(tasks) + len(kept),
        "wall_limit_s": args.wall_limit,
        "wall_s": round(time.perf_counter() - t0, 1), "target": TARGET, "rerun": rerun("FAMILY", "INDEX"),
        "again": str(args.again) if args.again else None, "rest_of": str(args.rest) if args.rest else None,
        "families": families, "runs": rows}, indent=1), encoding="utf-8")
    return 0 if all(f["success"] >= TARGET * f["runs"] for f in families.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())

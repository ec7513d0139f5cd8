"""Disturbance fuzzer: for every shipped scenario, each object the robot
handles is removed, moved or dropped at several moments of its handling
(approach, grasp, carry, pour, set down), each run reporting crashes,
anything lost and whether the task still completed.

    python bench/disturb.py [--scenarios toys experiment1 ...] [--limit N [--offset K]]
                            [--workers 2] [--out bench/results/disturb.json]
    python bench/disturb.py --again bench/results/disturb.json --out ...   (only the bad cases, again)

A baseline run of each scenario gives the moments: when each behaviour on
an object starts and how long it takes.  A case adds one timeline event
`after: {started: B}, delay: f * duration` with the fault.  The verdicts:

- crash: the run raised (any exception);
- lost: a nothing-lost check failed (a hand not empty, something on the
  floor the scenario did not drop, a handled object on no surface);
- completed: the task is done: every end-state expectation of the
  scenario (`expect.end`) holds and the run did not time out.  Required
  where the object stays on the table (`move`, `drop` onto the table); a
  `remove` or a drop to the floor may end in a clean stop instead.  The
  scenario's run expectations (order, absent, ...) describe the undisturbed
  run; a fault may change them (a repair moves something aside), so they
  are reported, not required.

    python bench/disturb.py --rescore bench/results/disturb.json

recomputes the verdicts and the table of a finished run with these rules.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import platform
import sys
import time
import traceback
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bt_exec.runner import Report, ScenarioRunner  # noqa: E402
from bt_exec.scenario import Scenario, load_scenario  # noqa: E402
from core.jobs import SWITCH_INTERVAL_S  # noqa: E402
from core.language import parse_behaviour  # noqa: E402
from core.ports import MemoryPort  # noqa: E402

#: moment -> (the verbs whose start it follows, fractions of that behaviour's duration)
MOMENTS: dict[str, tuple[tuple[str, ...], tuple[float, ...]]] = {
    "approach": (("grasp",), (0.3,)),
    "grasp": (("grasp",), (0.75, 0.92)),
    "carry": (("move", "throw", "put"), (0.3, 0.6)),
    "pour": (("pour", "sprinkle", "squeeze"), (0.5,)),
    "set down": (("locate",), (0.5, 0.85)),
}
#: Faults tried at each moment (a drop only where the robot may be holding it).
FAULTS: dict[str, tuple[str, ...]] = {
    "approach": ("remove", "move"),
    "grasp": ("remove", "move", "drop"),
    "carry": ("remove", "move", "drop", "drop to floor"),
    "pour": ("remove", "move", "drop"),
    "set down": ("remove", "move", "drop"),
}
MUST_COMPLETE = ("move", "drop")
BAD = ("crash", "lost", "incomplete (required)")


@dataclass(frozen=True)
class Case:
    scenario: str
    obj: str
    moment: str
    fault: str
    trigger: str
    delay: float

    def event(self, table: str) -> dict[str, Any]:
        """The timeline event; `table`: the one the object stands at (a move puts it elsewhere on it)."""
        d: dict[str, Any] = {self.fault.split()[0]: self.obj}
        if self.fault == "move":
            d["onto"] = table
        if self.fault == "drop to floor":
            d["floor"] = True
        return {"after": {"started": self.trigger}, "delay": round(self.delay, 3), "disturbance": d}


def _run(scenario: Scenario, source: str, memory: MemoryPort) -> Report:
    runner = ScenarioRunner(scenario, source, memory=memory)
    try:
        return runner.run()
    finally:
        runner.close()


def baseline(path: Path, memory: MemoryPort) -> tuple[Scenario, list[tuple[str, float, float]]]:
    """The scenario and (behaviour, start, duration) of each behaviour the robot executed."""
    scenario = load_scenario(path)
    runner = ScenarioRunner(scenario, str(path), memory=memory)
    try:
        runner.run()
        events = list(runner.log.events)
    finally:
        runner.close()
    out: list[tuple[str, float, float]] = []
    open_: dict[str, float] = {}
    for e in events:
        if e["kind"] == "started" and "behaviour" in e and not e.get("home"):
            open_.setdefault(" ".join(e["behaviour"]), e["t"])
        elif e["kind"] in ("finished", "failed") and "behaviour" in e:
            text = " ".join(e["behaviour"])
            if text in open_:
                start = open_.pop(text)
                out.append((str(parse_behaviour(text)), start, e["t"] - start))
    return scenario, out


def cases(name: str, executed: list[tuple[str, float, float]]) -> list[Case]:
    out: list[Case] = []
    seen: set[str] = set()
    for text, _, duration in executed:
        b = parse_behaviour(text)
        if text in seen or b.subject == "robot":
            continue
        seen.add(text)
        for moment, (verbs, fractions) in MOMENTS.items():
            if b.verb not in verbs:
                continue
            for f in fractions:
                for fault in FAULTS[moment]:
                    out.append(Case(name, b.subject, moment, fault, text, f * duration))
    return out


def _case_scenario(base: Scenario, case: Case) -> Scenario:
    data = base.model_dump(by_alias=True, exclude_defaults=True)
    event = case.event(base.world.table_of(case.obj) or base.world.robot.at)
    data["timeline"] = [*data.get("timeline", []), event]
    return Scenario.model_validate(data)


_MEMORY: MemoryPort | None = None


def _init() -> None:
    global _MEMORY
    from memory.episodic import EpisodicMemory
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    _MEMORY = EpisodicMemory.load()


def run_case(case: Case, memory: MemoryPort | None = None) -> dict[str, Any]:
    """One fuzzed run: the verdicts above, with the reasons."""
    memory = memory or _MEMORY
    assert memory is not None, "call _init() first"
    path = ROOT / "scenarios" / f"{case.scenario}.yaml"
    t0 = time.perf_counter()
    row: dict[str, Any] = {**asdict(case), "crash": None, "lost": [], "completed": False, "triggered": False}
    try:
        report = _run(_case_scenario(load_scenario(path), case), str(path), memory)
    except Exception as exc:  # the fuzzer's whole point: any exception is a finding
        row["crash"] = f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=6)}"
        row["wall_s"] = round(time.perf_counter() - t0, 2)
        return row
    checks = [e for e in report.expectations if e.get("check") == "nothing lost"]
    row["lost"] = [f"{e['expectation']}: {e['detail']}" for e in checks if not e["ok"]]
    own = [e for e in report.expectations if e.get("check") != "nothing lost"
           and not e["expectation"].startswith("timeline[")]
    row["triggered"] = not any(e["expectation"].startswith("timeline[") for e in report.expectations)
    row["completed"] = _completed(case.scenario, [f"{e['expectation']}: {e['detail']}" for e in own if not e["ok"]])
    #: the drop found no table below the hand: the object is on the floor, not on the table
    row["floored"] = any(e["expectation"] == "the scenario's drops to the floor" for e in checks)
    row["failed"] = [f"{e['expectation']}: {e['detail']}" for e in own if not e["ok"]]
    row["sim_s"], row["wall_s"] = report.sim_time_s, round(time.perf_counter() - t0, 2)
    return row


def _completed(scenario: str, failed: list[str]) -> bool:
    """No end-state expectation failed, and the run did not time out."""
    end = {e.text for e in load_scenario(ROOT / "scenarios" / f"{scenario}.yaml").expected_end()}
    return not any(f.split(": ")[0] in end or f.startswith("finishes within") for f in failed)


def rescore(path: Path) -> str:
    data = json.loads(path.read_text(encoding="utf-8"))
    for row in data["rows"]:
        if not row["crash"]:
            row["completed"] = _completed(row["scenario"], row.get("failed", []))
    data["verdicts"] = dict(Counter(verdict(r) for r in data["rows"]))
    path.write_text(json.dumps(data, indent=1), encoding="utf-8")
    return _table(data["rows"])


def verdict(row: dict[str, Any]) -> str:
    if row["crash"]:
        return "crash"
    if row["lost"]:
        return "lost"
    if not row["triggered"]:
        return "not triggered"
    if row["completed"]:
        return "completed"
    required = row["fault"] in MUST_COMPLETE and not row.get("floored")
    return "incomplete (required)" if required else "clean stop"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenarios", nargs="*", help="names in scenarios/ (default: all)")
    ap.add_argument("--limit", type=int, default=0, help="at most this many cases (spread evenly; 0: all)")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "disturb.json")
    ap.add_argument("--rescore", type=Path, help="recompute the verdicts of a finished run's JSON, and stop")
    ap.add_argument("--again", type=Path, help="run again only the cases a finished run's JSON found bad")
    ap.add_argument("--offset", type=int, default=0,
                    help="with --limit, start the even spread this many cases later (another sample of the same size)")
    ap.add_argument("--faults", nargs="*", help="only these faults (drop, 'drop to floor', move, remove; default: all)")
    args = ap.parse_args(argv)
    if args.rescore is not None:
        print(rescore(args.rescore))
        return 0
    names = args.scenarios or sorted(p.stem for p in (ROOT / "scenarios").glob("*.yaml"))
    _init()
    assert _MEMORY is not None
    t0 = time.perf_counter()
    all_cases: list[Case] = []
    if args.again is not None:
        before = json.loads(args.again.read_text(encoding="utf-8"))["rows"]
        all_cases = [Case(*(r[k] for k in ("scenario", "obj", "moment", "fault", "trigger", "delay"))) for r in before
                     if verdict(r) in BAD]
    for name in names if args.again is None else ():
        _, executed = baseline(ROOT / "scenarios" / f"{name}.yaml", _MEMORY)
        all_cases += cases(name, executed)
    if args.faults:
        all_cases = [c for c in all_cases if c.fault in args.faults]
    if args.limit and len(all_cases) > args.limit:
        step = len(all_cases) / args.limit
        all_cases = [all_cases[(int(i * step) + args.offset) % len(all_cases)] for i in range(args.limit)]
    print(f"{len(all_cases)} cases over {len(names)} scenarios", file=sys.stderr)
    rows: list[dict[str, Any]] = []
    args.out.parent.mkdir(parents=True, exist_ok=True)
    partial = args.out.with_suffix(".partial.jsonl")  # each row as it comes: an interrupted run keeps them
    with partial.open("w", encoding="utf-8") as sink:
        def keep(i: int, row: dict[str, Any]) -> None:
            rows.append(row)
            sink.write(json.dumps(row) + "\n")
            sink.flush()
            _progress(i, len(all_cases), row)
        if args.workers > 1:
            with multiprocessing.get_context("spawn").Pool(args.workers, initializer=_init) as pool:
                for i, row in enumerate(pool.imap_unordered(run_case, all_cases)):
                    keep(i, row)
        else:
            for i, case in enumerate(all_cases):
                keep(i, run_case(case, _MEMORY))
    partial.unlink()
    wall = time.perf_counter() - t0
    table = _table(rows)
    print(table)
    args.out.write_text(json.dumps({"machine": platform.processor() or platform.machine(), "wall_s": round(wall, 1),
                                    "runs": len(rows), "verdicts": dict(Counter(verdict(r) for r in rows)),
                                    "rows": rows}, indent=1), encoding="utf-8")
    bad = sum(verdict(r) in BAD for r in rows)
    return 1 if bad else 0


def _progress(i: int, n: int, row: dict[str, Any]) -> None:
    v = verdict(row)
    if v in BAD:
        print(f"[{i + 1}/{n}] {v}: {row['scenario']} {row['fault']} {row['obj']} at {row['moment']} "
              f"({row['trigger']} +{row['delay']:.2f} s): {row['crash'] or row['lost'] or row.get('failed')}",
              file=sys.stderr)
    elif (i + 1) % 25 == 0:
        print(f"[{i + 1}/{n}]", file=sys.stderr)


def _table(rows: list[dict[str, Any]]) -> str:
    verdicts = ("completed", "clean stop", "incomplete (required)", "lost", "crash", "not triggered")
    lines = ["| fault | runs | " + " | ".join(verdicts) + " |", "|---" * (2 + len(verdicts)) + "|"]
    faults = sorted({r["fault"] for r in rows})
    for fault in [*faults, "all"]:
        sel = [r for r in rows if fault in ("all", r["fault"])]
        counts = Counter(verdict(r) for r in sel)
        lines.append(f"| {fault} | {len(sel)} | " + " | ".join(str(counts.get(v, 0)) for v in verdicts) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())

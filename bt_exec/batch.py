"""Many scenario runs on Ray: each run a task for a worker actor (its own
process) that loads the memory once and runs scenarios one after another.

    plan(paths, seeds, layouts)  -> the runs, every scenario file checked first
    run_batch(runs, out, ...)    -> summary.json, summary.csv and summary.md in `out`

Every run writes its own folder (`runs/<scenario>/seed<S>-<layout>/`, as
`bt-exec run --out` does) and a `row.json` there once it is finished, which
`resume` reads instead of running it again.  A worker that dies (its
process killed, out of memory) is a failed run of class `worker died`; a
fresh worker takes its place and the batch goes on.

Ray starts locally with one CPU per worker, or joins a running cluster at
`address` (`ray start --head`).  Ray is an optional extra
(`pip install 'bt-exec[scale]'`): nothing else imports it.
"""

from __future__ import annotations

import csv
import json
import logging
import os
import re
import socket
import sys
import time
from collections import Counter, defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from core.errors import BtExecError, InputError

_log = logging.getLogger(__name__)

#: A batch of more runs than this is a typo, not an experiment.
MAX_RUNS = 100_000
FIELDS = ("scenario", "seed", "layout", "success", "failure_class", "wall_s", "sim_time_s", "repairs", "pauses",
          "run_dir")


class BatchError(BtExecError):
    """The batch cannot start (Ray missing, a cluster that does not answer)."""


@dataclass(frozen=True)
class RunSpec:
    """One run: a scenario file, a seed (None: the file's own) and a layout (None: as written)."""

    scenario: str
    seed: int | None
    layout: int | None
    run_dir: str  # relative to the batch folder


def parse_seeds(text: str) -> list[int]:
    """`0-9`, `1,4,7` or `3` (ranges and lists mixed: `0-2,10`)."""
    from core.cli_types import MAX_SEED

    seeds: list[int] = []
    for part in text.split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not m:
            raise InputError("--seeds", "", f"expected seeds like 0-9 or 1,4,7 (integers >= 0), got {text!r}")
        lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
        if hi < lo or hi > MAX_SEED or len(seeds) + hi - lo + 1 > MAX_RUNS:
            raise InputError("--seeds", "", f"expected ascending ranges of at most {MAX_RUNS} seeds up to "
                                            f"{MAX_SEED}, got {part.strip()!r}")
        seeds.extend(range(lo, hi + 1))
    return list(dict.fromkeys(seeds))


def check_files(paths: Sequence[str | Path]) -> list[str]:
    """One line per scenario file that is missing or invalid (empty: all good)."""
    from bt_exec.scenario import load_scenario

    problems = []
    for path in paths:
        try:
            load_scenario(path)
        except BtExecError as exc:
            problems.append(str(exc))
    return problems


def plan(paths: Sequence[str | Path], seeds: Sequence[int] | None = None, layouts: int = 0) -> list[RunSpec]:
    """The runs of a batch: every scenario x seed x layout.  `layouts` 0 runs
    each scenario as written; N runs layouts 0..N-1 (`bt_exec.layouts`)."""
    if not paths:
        raise InputError("batch", "scenarios", "expected at least one scenario file")
    if isinstance(layouts, bool) or not isinstance(layouts, int) or not 0 <= layouts <= MAX_RUNS:
        raise InputError("--layouts", "", f"expected a number of layouts from 0 to {MAX_RUNS}, got {layouts!r}")
    stems: Counter[str] = Counter()
    specs = []
    for path in paths:
        stem = Path(path).stem
        stems[stem] += 1
        name = stem if stems[stem] == 1 else f"{stem}-{stems[stem]}"
        seed_list: list[int | None] = list(seeds) if seeds else [None]
        for seed in seed_list:
            for lay in (list(range(layouts)) if layouts else [None]):
                which = ("own-seed" if seed is None else f"seed{seed}") + "-" + (
                    "as-written" if lay is None else f"layout{lay}")
                specs.append(RunSpec(str(Path(path).resolve()), seed, lay, f"runs/{name}/{which}"))
    if len(specs) > MAX_RUNS:
        raise InputError("batch", "runs", f"expected at most {MAX_RUNS} runs, got {len(specs)}")
    return specs


def failure_class(report: dict[str, Any], stopped: bool) -> str | None:
    """Why a run failed, one class per run (None: it succeeded)."""
    if report.get("success"):
        return None
    failed = [e for e in report.get("expectations", []) if not e.get("ok")]
    if report.get("interrupted"):
        return "interrupted"
    if any(e.get("check") == "nothing lost" for e in failed):
        return "lost"
    if report.get("timed_out"):
        return "timed out"
    if stopped:
        return "stopped (no executable behaviour)"
    if any(str(e.get("expectation", "")).startswith("timeline[") for e in failed):
        return "timeline event never happened"
    return "expectation failed"


def run_one(spec: RunSpec, out: str, memory: Any) -> dict[str, Any]:
    """One run inside a worker: the scenario (its layout drawn), run to its end
    with the worker's memory; the row of the summary."""
    from bt_exec.layouts import layout
    from bt_exec.runner import ScenarioRunner
    from bt_exec.scenario import load_scenario

    folder = Path(out) / spec.run_dir
    row = _failed_row(spec)
    t0 = time.perf_counter()
    try:
        scenario = load_scenario(spec.scenario)
        row["scenario"] = scenario.name
        if spec.layout is not None:
            scenario = layout(scenario, spec.layout, source=spec.scenario)
        runner = ScenarioRunner(scenario, spec.scenario, memory=memory, out=folder, seed=spec.seed)
        try:
            report = runner.run()
            stopped = bool(runner.log.of("stopped"))
        finally:
            runner.close()
        r = report.to_dict()
        row |= {"success": report.success, "failure_class": failure_class(r, stopped),
                "sim_time_s": report.sim_time_s, "repairs": len(report.repairs), "pauses": len(report.pauses),
                "seed": report.provenance.get("seed")}
    except InputError as exc:  # a layout that cannot be drawn, a fault that no longer fits
        row |= {"failure_class": "bad input", "error": str(exc)}
    except Exception as exc:  # a bug of ours: this run fails, the batch goes on
        row |= {"failure_class": "crash", "error": f"{type(exc).__name__}: {exc}"}
    row["wall_s"] = round(time.perf_counter() - t0, 3)
    _write_row(folder, row)
    return row


def _failed_row(spec: RunSpec, cls: str | None = None, error: str | None = None) -> dict[str, Any]:
    """A summary row for `spec` that has not succeeded (yet): what a run fills in, or what a dead worker leaves."""
    return {"scenario": Path(spec.scenario).stem, "seed": spec.seed, "layout": spec.layout, "success": False,
            "failure_class": cls, "wall_s": 0.0, "sim_time_s": 0.0, "repairs": 0, "pauses": 0,
            "run_dir": spec.run_dir, "error": error}


def _write_row(folder: Path, row: dict[str, Any]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "row.json").write_text(json.dumps(row, indent=1), encoding="utf-8")


class _Worker:
    """A Ray actor: a process of its own that loads the memory once."""

    def __init__(self) -> None:
        # what the CLI sets for its process; this process is the batch's own
        from core.jobs import SWITCH_INTERVAL_S

        sys.setswitchinterval(SWITCH_INTERVAL_S)
        import torch

        torch.set_num_threads(1)
        from bt_exec.backends import load_memory

        self.memory = load_memory()

    def run(self, spec: RunSpec, out: str, fn: Callable[[RunSpec, str, Any], dict[str, Any]]) -> dict[str, Any]:
        return fn(spec, out, self.memory)


def _reachable(address: str) -> None:
    """A cluster address must answer before Ray is asked (Ray waits a long time for one that does not)."""
    host, _, port = address.rpartition(":")
    if address == "auto":
        return
    if not host or not port.isdigit():
        raise InputError("--address", "", f"expected HOST:PORT of a Ray head node, got {address!r}")
    try:
        with socket.create_connection((host, int(port)), timeout=3):
            pass
    except OSError as exc:
        raise BatchError(f"--address: no Ray head node answers at {address} ({exc.strerror or exc})") from None


def _init_ray(workers: int, address: str | None) -> Any:
    try:
        import ray
    except ImportError:
        raise BatchError("bt-exec batch needs Ray: pip install 'bt-exec[scale]'") from None
    if address is not None:
        _reachable(address)
        ray.init(address=address, include_dashboard=False, log_to_driver=False, logging_level=logging.WARNING)
    else:
        ray.init(address="local", num_cpus=workers, include_dashboard=False, log_to_driver=False, logging_level=logging.WARNING)
    return ray


def run_batch(runs: Sequence[RunSpec], out: str | Path, *, workers: int | None = None, address: str | None = None,
              resume: bool = False, progress: bool = False,
              fn: Callable[[RunSpec, str, Any], dict[str, Any]] = run_one) -> dict[str, Any]:
    """Run every spec on `workers` Ray actors and write the summaries into
    `out`; returns the summary.  `fn` is what a worker does with one run
    (default `run_one`)."""
    from core.paths import writable_folder

    folder = writable_folder(out, "--out").resolve()
    workers = workers or os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 512:
        raise InputError("--workers", "", f"expected a number of workers from 1 to 512, got {workers!r}")
    done: dict[str, dict[str, Any]] = {}
    if resume:
        for spec in runs:
            row = _finished(folder / spec.run_dir)
            if row is not None:
                done[spec.run_dir] = row
    todo = [s for s in runs if s.run_dir not in done]
    t0 = time.perf_counter()
    rows = dict(done)
    startup = 0.0
    if todo:
        ray = _init_ray(workers, address)
        try:
            actor_cls = ray.remote(num_cpus=1, max_restarts=0)(_Worker)
            pool = [actor_cls.remote() for _ in range(min(workers, len(todo)))]
            ray.get([a.__ray_ready__.remote() for a in pool])
            startup = time.perf_counter() - t0
            rows |= _drive(ray, actor_cls, pool, todo, str(folder), fn, progress)
        finally:
            ray.shutdown()
    ordered = [rows[s.run_dir] for s in runs]
    summary = _summary(ordered, time.perf_counter() - t0, startup, workers, len(done))
    _write_summaries(folder, summary)
    return summary


def _drive(ray: Any, actor_cls: Any, pool: list[Any], todo: list[RunSpec], out: str,
           fn: Callable[[RunSpec, str, Any], dict[str, Any]], progress: bool) -> dict[str, dict[str, Any]]:
    queue = list(todo)
    flying: dict[Any, tuple[Any, RunSpec]] = {}
    rows: dict[str, dict[str, Any]] = {}
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(todo), unit="run", leave=False, dynamic_ncols=True)

    def submit(actor: Any) -> None:
        if queue:
            spec = queue.pop(0)
            flying[actor.run.remote(spec, out, fn)] = (actor, spec)

    for actor in pool:
        submit(actor)
    try:
        while flying:
            [ref], _ = ray.wait(list(flying), num_returns=1)
            actor, spec = flying.pop(ref)
            try:
                row = ray.get(ref)
            except ray.exceptions.RayActorError as exc:
                row = _died(spec, out, exc)
                ray.kill(actor)
                actor = actor_cls.remote()  # a fresh worker takes its place
            except ray.exceptions.RayTaskError as exc:
                row = _died(spec, out, exc, "crash")
            rows[spec.run_dir] = row
            if bar is not None:
                bar.update(1)
            submit(actor)
    finally:
        if bar is not None:
            bar.close()
    return rows


def _died(spec: RunSpec, out: str, exc: Exception, cls: str = "worker died") -> dict[str, Any]:
    first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    row = _failed_row(spec, cls, first[:300])
    _write_row(Path(out) / spec.run_dir, row | {"finished": False})
    return row


def _finished(folder: Path) -> dict[str, Any] | None:
    """A run's row when it finished (its report written); None to run it again."""
    try:
        row = json.loads((folder / "row.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(row, dict) or row.get("finished") is False or not (folder / "report.json").exists():
        return None
    return row


def _summary(rows: list[dict[str, Any]], wall: float, startup: float, workers: int, resumed: int) -> dict[str, Any]:
    classes = Counter(str(r["failure_class"]) for r in rows if not r["success"])
    per: dict[str, list[bool]] = defaultdict(list)
    for r in rows:
        per[str(r["scenario"])].append(bool(r["success"]))
    passed = sum(bool(r["success"]) for r in rows)
    totals = {"runs": len(rows), "passed": passed, "pass_rate": round(passed / len(rows), 4) if rows else 0.0,
              "failure_classes": dict(classes.most_common()), "workers": workers, "resumed": resumed,
              "wall_s": round(wall, 3), "startup_s": round(startup, 3),
              "runs_per_min": round(60 * (len(rows) - resumed) / wall, 3) if wall > 0 and len(rows) > resumed else 0.0,
              "per_scenario": {k: {"runs": len(v), "passed": sum(v)} for k, v in sorted(per.items())}}
    return {"runs": [{k: r.get(k) for k in (*FIELDS, "error")} for r in rows], "totals": totals}


def _write_summaries(folder: Path, summary: dict[str, Any]) -> None:
    (folder / "summary.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
    with (folder / "summary.csv").open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=[*FIELDS, "error"])
        writer.writeheader()
        writer.writerows(summary["runs"])
    t = summary["totals"]
    lines = [f"# Batch: {t['passed']}/{t['runs']} runs succeeded ({100 * t['pass_rate']:.1f} %)", "",
             f"{t['workers']} workers, {t['wall_s']:.1f} s wall (start-up {t['startup_s']:.1f} s), "
             f"{t['runs_per_min']:.2f} runs/min" + (f"; {t['resumed']} runs resumed" if t["resumed"] else ""), "",
             "| scenario | runs | passed | pass rate |", "|---|---:|---:|---:|"]
    lines += [f"| {k} | {v['runs']} | {v['passed']} | {100 * v['passed'] / v['runs']:.0f} % |"
              for k, v in t["per_scenario"].items()]
    lines += ["", "| failure class | runs |", "|---|---:|"]
    lines += [f"| {k} | {v} |" for k, v in t["failure_classes"].items()] or ["| (none) | 0 |"]
    (folder / "summary.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


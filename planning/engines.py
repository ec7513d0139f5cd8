"""Planning engines behind one small interface, chosen by name.

The registry maps a name to "module:Class"; a module is imported only when
its engine is first asked for, and an unknown name gets an error listing
what is available.  Engines return an `EngineResult`; finding no plan is a
status, never an exception.
"""

from __future__ import annotations

import importlib
import os
import time
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, ClassVar, Protocol

from core.errors import EngineNotFoundError
from planning.domain import UP_LOCK

ENGINES: dict[str, str] = {
    "pyperplan": "planning.engines:PyperplanFFEngine",
    "pyperplan-gbf": "planning.engines:PyperplanGBFEngine",
    "fast-downward": "planning.engines:FastDownwardEngine",
}
#: Fast Downward's FF-like configuration: lazy greedy search on hFF with
#: preferred operators (FF's helpful actions).
FD_SEARCH = "let(hff,ff(),lazy_greedy([hff],preferred=[hff]))"


class EngineStatus(StrEnum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"
    ERROR = "error"


@dataclass(frozen=True)
class EngineResult:
    status: EngineStatus
    plan: Any  # unified_planning.plans.SequentialPlan | None
    time_s: float
    strategy: str = ""
    detail: str = ""


class RepairEngine(Protocol):
    name: str

    def solve(self, problem: Any, timeout: float) -> EngineResult: ...


def available_engines() -> tuple[str, ...]:
    return tuple(ENGINES)


def get_engine(name: str) -> RepairEngine:
    if name not in ENGINES:
        raise EngineNotFoundError(f"unknown planning engine '{name}'; available: {', '.join(ENGINES)}")
    module, _, cls = ENGINES[name].partition(":")
    engine: RepairEngine = getattr(importlib.import_module(module), cls)()
    return engine


class _UPEngine:
    """An engine run through unified-planning's OneshotPlanner."""

    name = ""
    up_name = ""
    params: ClassVar[dict[str, Any]] = {}

    def solve(self, problem: Any, timeout: float) -> EngineResult:
        from unified_planning.engines import PlanGenerationResultStatus as S
        from unified_planning.shortcuts import OneshotPlanner, get_environment

        start = time.perf_counter()
        with UP_LOCK:
            env = get_environment()
            env.credits_stream = None
            self._prepare(env)
            try:
                with OneshotPlanner(name=self.up_name, params=dict(self.params)) as planner:
                    planner.skip_checks = True  # tests check that each engine supports the domain's kind
                    self._configure(planner)
                    result = planner.solve(problem, timeout=timeout)
            except Exception as exc:  # an engine crash is an outcome, reported with its reason
                return EngineResult(EngineStatus.ERROR, None, time.perf_counter() - start, detail=str(exc))
        elapsed = time.perf_counter() - start
        strategy = str(result.metrics.get("strategy", "")) if result.metrics else ""
        if result.status in (S.SOLVED_SATISFICING, S.SOLVED_OPTIMALLY):
            return EngineResult(EngineStatus.SOLVED, result.plan, elapsed, strategy)
        if result.status in (S.UNSOLVABLE_PROVEN, S.UNSOLVABLE_INCOMPLETELY):
            return EngineResult(EngineStatus.UNSOLVABLE, None, elapsed, strategy, "no plan exists"
                                if result.status == S.UNSOLVABLE_PROVEN else "search found no plan")
        if result.status == S.TIMEOUT:
            return EngineResult(EngineStatus.TIMEOUT, None, elapsed, strategy, f"no plan within {timeout:.2f} s")
        logs = " ".join(str(m.message) for m in (result.log_messages or []))[-300:]
        return EngineResult(EngineStatus.ERROR, None, elapsed, strategy, f"{result.status.name}: {logs}".strip())

    def _prepare(self, env: Any) -> None:
        pass

    def _configure(self, planner: Any) -> None:
        pass


class PyperplanFFEngine(_UPEngine):
    """FF's strategy: enforced hill-climbing with hFF and helpful actions over
    a goal agenda, falling back to greedy best-first search with hFF."""

    name = "pyperplan"
    up_name = "pyperplan-ff"
    params: ClassVar[dict[str, Any]] = {"search": "ehs", "heuristic": "hff"}

    def _prepare(self, env: Any) -> None:
        from planning.pyperplan_ff import register

        register(env)


class PyperplanGBFEngine(PyperplanFFEngine):
    """Greedy best-first search with hFF alone (no hill-climbing, no agenda)."""

    name = "pyperplan-gbf"
    params: ClassVar[dict[str, Any]] = {"search": "gbf", "heuristic": "hff", "goal_agenda": False, "fallback": None}


class FastDownwardEngine(_UPEngine):
    name = "fast-downward"
    up_name = "fast-downward"
    params: ClassVar[dict[str, Any]] = {"fast_downward_search_config": FD_SEARCH}

    def _configure(self, planner: Any) -> None:
        """The translator's output goes beside the plan file, in the solve's
        own temporary folder: Fast Downward writes `output.sas` into the
        working directory, so two processes repairing at once (a batch's
        workers) read each other's task and reported 'no plan'."""
        base_cmd = planner._base_cmd

        def cmd(plan_filename: str) -> list[str]:
            return [*base_cmd(plan_filename), "--sas-file", os.path.join(os.path.dirname(plan_filename), "output.sas")]

        planner._base_cmd = cmd

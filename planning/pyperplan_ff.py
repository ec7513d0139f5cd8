"""FF's own search strategy on pyperplan, as a unified-planning engine.

up-pyperplan runs pyperplan's searches but not FF's strategy in full: it
calls them without helpful actions, has no goal agenda, and ignores time
limits.  `PyperplanFF` extends it (registered as `pyperplan-ff`):

- it takes the domain's negative and universal conditions, compiling them
  away with unified-planning's quantifier and negative-condition removers,
  since pyperplan reads STRIPS only;
- `helpful_actions`: enforced hill-climbing expands only the actions of the
  relaxed plan (FF's helpful actions), as pyperplan's `use_preferred_ops`;
- `goal_agenda`: the goals are reached one after another in the order the
  problem states them, each stage searched from where the last ended while
  keeping every earlier goal (FF's goal agenda).  Without it, hFF on a goal
  such as "every blocker set aside, hands empty" rises after each grasp and
  hill-climbing breadth-first-searches huge plateaus;
- `timeout`: the heuristic checks a deadline on every evaluation, so a
  search stops within one evaluation of its limit.

When hill-climbing fails (it is incomplete), each stage falls back to
complete greedy best-first search with hFF, as FF does.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import IO, Any

import unified_planning as up
from pyperplan.heuristics.relaxation import hFFHeuristic
from pyperplan.planner import SEARCHES, _ground
from unified_planning.engines import CompilationKind, PlanGenerationResult, PlanGenerationResultStatus
from unified_planning.engines.compilers import NegativeConditionsRemover, QuantifiersRemover
from unified_planning.model import ProblemKind
from up_pyperplan.engine import EngineImpl

ENGINE_NAME = "pyperplan-ff"


class SearchTimeout(Exception):
    """Raised inside a search when its deadline has passed."""


class _DeadlineHFF(hFFHeuristic):  # type: ignore[misc]
    """hFF with a deadline, and every tie broken by the facts' names.

    pyperplan queues a state's facts, and a relaxed operator's effects, in
    the order of a set of strings, which Python's per-process string hashing
    changes from one process to the next: the cheapest achiever chosen among
    equals, and so hFF and the plan, differed between two runs of one
    repair (two blockers set aside by the left hand in one process, by the
    right in another)."""

    def __init__(self, task: Any, deadline: float) -> None:
        super().__init__(task)
        self.deadline = deadline
        self.evaluations = 0
        for op in self.operators:
            op.add_effects = tuple(sorted(op.add_effects))

    def dijkstra(self, queue: list[Any]) -> None:
        if queue:  # the state's facts, queued in a set's order: numbered by name instead
            first = min(entry[1] for entry in queue)
            ordered = sorted(queue, key=lambda entry: (entry[0], entry[2].name))
            queue[:] = [(d, first + i, fact) for i, (d, _, fact) in enumerate(ordered)]  # sorted: a heap already
        super().dijkstra(queue)

    def _tick(self) -> None:
        self.evaluations += 1
        if time.perf_counter() > self.deadline:
            raise SearchTimeout

    def __call__(self, node: Any) -> Any:
        self._tick()
        return super().__call__(node)

    def calc_h_with_plan(self, node: Any) -> Any:
        self._tick()
        return super().calc_h_with_plan(node)


class PyperplanFF(EngineImpl):  # type: ignore[misc]
    def __init__(self, search: str = "ehs", heuristic: str = "hff", helpful_actions: bool = True,
                 goal_agenda: bool = True, fallback: str | None = "gbf") -> None:
        if heuristic != "hff":
            raise up.exceptions.UPUsageError(f"{ENGINE_NAME} runs FF's strategy and needs heuristic 'hff', got {heuristic!r}")
        if search not in ("ehs", "gbf"):
            raise up.exceptions.UPUsageError(f"{ENGINE_NAME}: search must be 'ehs' or 'gbf', got {search!r}")
        super().__init__(search, heuristic)
        self._search_name = search
        self._helpful = helpful_actions
        self._agenda = goal_agenda
        self._fallback = fallback
        self.last_stats: dict[str, Any] = {}

    @property
    def name(self) -> str:
        return "PyperplanFF"

    @staticmethod
    def supported_kind() -> ProblemKind:
        kind = EngineImpl.supported_kind()
        kind.set_conditions_kind("NEGATIVE_CONDITIONS")
        kind.set_conditions_kind("UNIVERSAL_CONDITIONS")
        kind.set_effects_kind("FORALL_EFFECTS")
        return kind

    @staticmethod
    def supports(problem_kind: ProblemKind) -> bool:
        return bool(problem_kind <= PyperplanFF.supported_kind())

    @staticmethod
    def supports_compilation(compilation_kind: CompilationKind) -> bool:
        return False

    def _solve(self, problem: Any, heuristic: Callable[[Any], float | None] | None = None,
               timeout: float | None = None, output_stream: IO[str] | None = None) -> PlanGenerationResult:
        start = time.perf_counter()
        deadline = start + (timeout if timeout is not None else float("inf"))
        compiled, map_back = compile_for_pyperplan(problem)
        self.pyp_types: dict[str, Any] = {}
        task = _trim(_ground(self._convert_problem(self._convert_domain(compiled), compiled)))
        task.operators.sort(key=lambda op: op.name)  # grounded in a set's order, which differs between processes
        stats: dict[str, Any] = {"operators": len(task.operators), "ground_s": time.perf_counter() - start}
        try:
            names = self._plan(task, compiled, deadline, stats)
        except SearchTimeout:
            self.last_stats = stats | {"search_s": time.perf_counter() - start}
            return PlanGenerationResult(PlanGenerationResultStatus.TIMEOUT, None, self.name, metrics=_metrics(stats))
        self.last_stats = stats | {"search_s": time.perf_counter() - start}
        if names is None:
            return PlanGenerationResult(PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY, None, self.name,
                                        metrics=_metrics(stats))
        actions = [map_back(self._convert_string_to_action_instance(n, compiled)) for n in names]
        return PlanGenerationResult(PlanGenerationResultStatus.SOLVED_SATISFICING, up.plans.SequentialPlan(actions),
                                    self.name, metrics=_metrics(stats))

    def _plan(self, task: Any, compiled: Any, deadline: float, stats: dict[str, Any]) -> list[str] | None:
        goals, init = frozenset(task.goals), task.initial_state
        stages = _agenda(compiled, goals) if self._agenda else [goals]
        state, plan = task.initial_state, []
        strategies: list[str] = []
        # one heuristic for all stages: building hFF's tables costs more than
        # an evaluation, and only its goal set changes between stages
        h = _DeadlineHFF(task, deadline)
        for stage_goals in stages:
            task.initial_state, task.goals = state, stage_goals
            h.goals = stage_goals
            found = self._search_stage(task, h, strategies)
            if found is None:
                break
            plan += found
            state = _apply(task, state, found)
        else:
            stats["strategy"] = _summary(strategies)
            return [op.name for op in plan]
        # the agenda led into a dead end: plan for all goals at once, completely
        task.initial_state, task.goals = init, goals
        strategies.append("gbf+hff (no agenda)")
        h.goals = goals
        found = SEARCHES["gbf"](task, h, True)
        stats["strategy"] = _summary(strategies)
        return None if found is None else [op.name for op in found]

    def _search_stage(self, task: Any, h: _DeadlineHFF, strategies: list[str]) -> list[Any] | None:
        if task.goal_reached(task.initial_state):
            return []
        order = [self._search_name] + ([self._fallback] if self._fallback and self._fallback != self._search_name else [])
        for name in order:
            result = SEARCHES[name](task, h, self._helpful)
            if result is not None:
                strategies.append(f"{name}+hff" + ("+helpful" if self._helpful else ""))
                return list(result)
        return None


def compile_for_pyperplan(problem: Any) -> tuple[Any, Callable[[Any], Any]]:
    """Quantifiers, then negative conditions, compiled away; and the map back."""
    quantifiers, negatives = QuantifiersRemover(), NegativeConditionsRemover()
    quantifiers.skip_checks = negatives.skip_checks = True
    q = quantifiers.compile(problem, CompilationKind.QUANTIFIERS_REMOVING)
    n = negatives.compile(q.problem, CompilationKind.NEGATIVE_CONDITIONS_REMOVING)

    def map_back(ai: Any) -> Any:
        return q.map_back_action_instance(n.map_back_action_instance(ai))

    return n.problem, map_back


def _trim(task: Any) -> Any:
    """Simplify the grounded task without changing its plans.

    - Facts true at the start that no operator deletes stay true: they are
      dropped from preconditions, add effects and goals.  The domain's
      "nothing blocks ?x" precondition expands to one such fact per object
      pair, and hFF pays for every precondition on every evaluation.
    - Facts no operator reads or writes and no goal names are dropped:
      negative-condition compilation doubles the fluents and pyperplan keeps
      every grounded fact, while hFF resets every fact on each evaluation.
    """
    deleted: set[str] = set()
    for op in task.operators:
        deleted |= op.del_effects
    always = frozenset(task.initial_state) - deleted
    for op in task.operators:
        op.preconditions = op.preconditions - always
        op.add_effects = op.add_effects - always
    task.goals = frozenset(task.goals) - always
    used = set(task.goals)
    for op in task.operators:
        used |= op.preconditions | op.add_effects | op.del_effects
    task.facts = task.facts & used
    task.initial_state = frozenset(task.initial_state & used)
    return task


def _agenda(compiled: Any, goals: frozenset[str]) -> list[frozenset[str]]:
    """Cumulative goal sets, one more goal fact per stage, in problem order."""
    ordered: list[str] = []
    for g in compiled.goals:
        for fact in (g.args if g.is_and() else [g]):
            name = "(" + " ".join([fact.fluent().name, *(a.object().name for a in fact.args)]) + ")"
            if name in goals and name not in ordered:
                ordered.append(name)
    ordered += sorted(goals - set(ordered))
    return [frozenset(ordered[: i + 1]) for i in range(len(ordered))]


def _apply(task: Any, state: frozenset[str], ops: list[Any]) -> frozenset[str]:
    for op in ops:
        state = op.apply(state)
    return state


def _summary(strategies: list[str]) -> str:
    return ", ".join(f"{s} x{strategies.count(s)}" for s in dict.fromkeys(strategies)) or "none needed"


def _metrics(stats: dict[str, Any]) -> dict[str, str]:
    return {k: str(v) for k, v in stats.items()}


def register(env: Any = None) -> None:
    """Make `OneshotPlanner(name="pyperplan-ff")` available (idempotent)."""
    env = env or up.environment.get_environment()
    if ENGINE_NAME not in env.factory.engines:
        env.factory.add_engine(ENGINE_NAME, __name__, "PyperplanFF")
